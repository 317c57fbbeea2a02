#include "grasp/app/watchdog.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <chrono>

#include <fmt/format.h>

namespace grasp::app {

std::int64_t systemd_ping_interval_us() noexcept {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) <= 0) return 0;
  return static_cast<std::int64_t>(usec / 2);
}

bool notify_systemd(const std::string& message) noexcept { return sd_notify(0, message.c_str()) > 0; }

std::int64_t LoopWatchdog::check_period_us() const noexcept {
  std::int64_t p = 100'000;
  if (cfg_.stall_limit_us > 0) p = std::min(p, std::max<std::int64_t>(1'000, cfg_.stall_limit_us / 5));
  if (cfg_.ping_interval_us > 0) p = std::min(p, std::max<std::int64_t>(1'000, cfg_.ping_interval_us / 4));
  return p;
}

void LoopWatchdog::check(std::int64_t now_us) {
  const std::uint64_t t = ticks_();
  if (t != last_ticks_) {
    last_ticks_ = t;
    last_advance_us_ = now_us;
  }
  if (!ready_) {
    if (t == 0) return;
    ready_ = true;
    last_advance_us_ = now_us;
    last_ping_us_ = now_us;
    notify_systemd(cfg_.ready_status.empty() ? "READY=1" : "READY=1\nSTATUS=" + cfg_.ready_status);
    return;
  }
  if (stalled_) return;
  if (cfg_.stall_limit_us > 0 && now_us - last_advance_us_ > cfg_.stall_limit_us) {
    stalled_ = true;
    if (on_stall_) on_stall_();
    notify_systemd(fmt::format("STATUS=rt loop stalled for {} ms at tick {}: outputs off, watchdog pings stopped",
                               (now_us - last_advance_us_) / 1000, t));
    return;
  }
  if (cfg_.ping_interval_us > 0 && now_us - last_ping_us_ >= cfg_.ping_interval_us) {
    last_ping_us_ = now_us;
    ++pings_;
    notify_systemd("WATCHDOG=1");
  }
}

void LoopWatchdogThread::start() {
  stop_.store(false);
  thread_ = std::thread([this] {
    const auto period = std::chrono::microseconds(dog_.check_period_us());
    auto next = std::chrono::steady_clock::now();
    while (!stop_.load()) {
      dog_.check(
          std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
              .count());
      next += period;
      std::this_thread::sleep_until(next);
    }
  });
}

void LoopWatchdogThread::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

}  // namespace grasp::app
