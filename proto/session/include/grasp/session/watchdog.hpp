#pragma once
// Heartbeat bookkeeping for one connection (pure; times are inputs, in µs on any one monotonic
// timeline). Both ends send a Heartbeat every period and declare the link lost when nothing
// authenticated arrived for miss_limit periods (3 x 200 ms by default: lost after 600 ms).

#include <cstdint>

#include "grasp/proto/result.hpp"

namespace grasp::session {

struct HeartbeatConfig {
  std::int64_t period_ms = 200;  // 5 Hz
  int miss_limit = 3;            // periods without any received message -> lost
};

// Both daemons' rule, naming the key: "link.heartbeat_period_ms: must be in [10, 60000], got 5".
Status validate(const HeartbeatConfig& cfg);

class Watchdog {
 public:
  explicit Watchdog(const HeartbeatConfig& cfg) noexcept
      : period_us_(cfg.period_ms * 1000), limit_us_(cfg.period_ms * 1000 * cfg.miss_limit) {}

  // The connection came up (or was reset) at now_us: counts as a reception.
  void start(std::int64_t now_us) noexcept {
    last_rx_us_ = now_us;
    next_tx_us_ = now_us;
  }
  // An authenticated message arrived.
  void on_receive(std::int64_t now_us) noexcept {
    if (now_us > last_rx_us_) last_rx_us_ = now_us;
  }
  // True when a heartbeat is due; advances the schedule by whole periods (no burst after a stall).
  bool heartbeat_due(std::int64_t now_us) noexcept {
    if (now_us < next_tx_us_) return false;
    while (next_tx_us_ <= now_us) next_tx_us_ += period_us_;
    return true;
  }
  // More than miss_limit periods since the last reception.
  [[nodiscard]] bool lost(std::int64_t now_us) const noexcept { return now_us - last_rx_us_ > limit_us_; }
  [[nodiscard]] std::int64_t last_rx_us() const noexcept { return last_rx_us_; }
  [[nodiscard]] std::int64_t period_us() const noexcept { return period_us_; }

 private:
  std::int64_t period_us_;
  std::int64_t limit_us_;
  std::int64_t last_rx_us_ = 0;
  std::int64_t next_tx_us_ = 0;
};

}  // namespace grasp::session
