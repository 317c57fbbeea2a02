#pragma once
// The loop watchdog: tells systemd that the daemon is up (READY=1) and alive (WATCHDOG=1), from
// a non-RT thread that watches the RT loop's tick counter, so a hung loop stops the pings even
// though the rest of the process still runs.
//
// Lifecycle: LoopWatchdog(config, ticks, on_stall) -> check(now_us) every check_period_us()
// (LoopWatchdogThread does this on its own thread) -> stop the checks before the loop stops on
// purpose (a stopped loop would read as a stall).
//
// check():
//   - READY=1 (with a STATUS= line) once the counter shows the first tick; nothing before that,
//     so a loop that never starts never reports ready (systemd's start timeout then applies).
//   - WATCHDOG=1 every ping_interval_us (half of systemd's WatchdogSec, from WATCHDOG_USEC; 0 =
//     no watchdog configured, no pings), but only while the counter advanced within
//     stall_limit_us.
//   - A counter that has not moved for more than stall_limit_us is a stall: on_stall() runs once
//     (the daemon switches the outputs off, output_gate.hpp), a STATUS= line says so, and no
//     WATCHDOG=1 is sent again: systemd kills the process after WatchdogSec and restarts it.
//     stall_limit_us 0 = no stall check (sim lockstep, where the loop waits for the host's
//     replies on simulated time).
// Messages go through sd_notify(3), which honours $NOTIFY_SOCKET and does nothing without it.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

namespace grasp::app {

struct WatchdogConfig {
  std::int64_t stall_limit_us = 500'000;  // run.loop_stall_ms
  std::int64_t ping_interval_us = 0;      // 0 = no WATCHDOG=1 (systemd's watchdog is off)
  std::string ready_status;               // STATUS= text sent with READY=1
};

// systemd's watchdog interval for this process (sd_watchdog_enabled), halved as sd_watchdog_enabled(3)
// recommends; 0 when WatchdogSec is not set or WATCHDOG_PID names another process.
[[nodiscard]] std::int64_t systemd_ping_interval_us() noexcept;

// Sends one notification (sd_notify); false when it could not be sent or there is no socket.
bool notify_systemd(const std::string& message) noexcept;

class LoopWatchdog {
 public:
  LoopWatchdog(WatchdogConfig config, std::function<std::uint64_t()> ticks, std::function<void()> on_stall)
      : cfg_(std::move(config)), ticks_(std::move(ticks)), on_stall_(std::move(on_stall)) {}

  void check(std::int64_t now_us);

  [[nodiscard]] bool ready() const noexcept { return ready_; }
  [[nodiscard]] bool stalled() const noexcept { return stalled_; }
  [[nodiscard]] std::uint64_t pings() const noexcept { return pings_; }
  // How often check() should run: often enough to see a stall within a fifth of its limit and to
  // ping on time.
  [[nodiscard]] std::int64_t check_period_us() const noexcept;

 private:
  WatchdogConfig cfg_;
  std::function<std::uint64_t()> ticks_;
  std::function<void()> on_stall_;
  bool ready_ = false;
  bool stalled_ = false;
  std::uint64_t last_ticks_ = 0;
  std::int64_t last_advance_us_ = 0;
  std::int64_t last_ping_us_ = 0;
  std::uint64_t pings_ = 0;
};

// Runs LoopWatchdog::check on its own (non-RT) thread on the steady clock.
class LoopWatchdogThread {
 public:
  explicit LoopWatchdogThread(LoopWatchdog& dog) : dog_(dog) {}
  ~LoopWatchdogThread() { stop(); }
  void start();
  void stop();

 private:
  LoopWatchdog& dog_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace grasp::app
