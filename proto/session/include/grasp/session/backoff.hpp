#pragma once
// Reconnect delays: exponential backoff with jitter (pure; the caller supplies the randomness).
//
//   delay_n = min(max_ms, initial_ms * multiplier^n) * (1 - jitter * u),  u in [0, 1)
//
// n counts consecutive failures since the last reset(). Jitter only ever shortens the delay,
// so max_ms stays a hard ceiling, and robots that lost the host together do not reconnect in
// lock-step. With jitter = 0 the sequence is deterministic.

#include <cstdint>

#include "grasp/proto/result.hpp"

namespace grasp::session {

struct BackoffConfig {
  std::int64_t initial_ms = 100;
  std::int64_t max_ms = 5'000;
  double multiplier = 2.0;  // >= 1
  double jitter = 0.5;      // [0, 1]
};

// Names the offending field: "backoff.multiplier: must be >= 1, got 0.5".
Status validate(const BackoffConfig& cfg);

class Backoff {
 public:
  explicit Backoff(const BackoffConfig& cfg) noexcept : cfg_(cfg) {}

  // The delay before the next attempt; advances the failure count. `u` in [0, 1) (clamped).
  std::int64_t next_delay_ms(double u) noexcept;
  // After a successful connection: the next failure starts again at initial_ms.
  void reset() noexcept { failures_ = 0; }
  [[nodiscard]] std::uint32_t failures() const noexcept { return failures_; }
  [[nodiscard]] const BackoffConfig& config() const noexcept { return cfg_; }

 private:
  BackoffConfig cfg_;
  std::uint32_t failures_ = 0;
};

}  // namespace grasp::session
