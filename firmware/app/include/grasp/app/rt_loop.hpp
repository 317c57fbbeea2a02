#pragma once
// The firmware's fixed-rate real-time loop.
//
// Lifecycle: RtLoop loop(clock, config) (allocates the histograms; not RT) -> on the loop
// thread: make_thread_realtime(...) once, then loop.run(task, stop) -> run returns when `stop`
// is set (checked once per tick) or after max_ticks -> read stats() (after run returns).
//
// Each tick: sleep to the absolute deadline (next += period), then task.read -> update ->
// write, then record wake-up latency (wake - deadline) and compute time into the preallocated
// histograms. An overrun (the tick ended after the next deadline) is counted and the missed
// periods are skipped, so the loop never bursts to catch up. run() itself never allocates,
// locks or logs: the daemon logs the counters from another thread.
//
// The Clock is injected: SteadyClock on the Pi; ManualClock/LockstepClock make the simulator
// run the same loop in lockstep, faster than real time.

#include <atomic>
#include <cstdint>
#include <string>

#include "grasp/app/histogram.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

struct LoopConfig {
  double rate_hz = 50.0;    // [1, 1000]
  int rt_priority = 50;     // SCHED_FIFO priority [1, 99] (ros2_control's default)
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;             // pin the loop thread to this CPU; -1 = no pinning
  std::int64_t histogram_max_us = 10'000;
};
Status validate(const LoopConfig& config);
[[nodiscard]] std::int64_t period_us(const LoopConfig& config) noexcept;

struct TickInfo {
  std::uint64_t tick = 0;        // 0-based count of executed ticks
  std::int64_t deadline_us = 0;  // the absolute deadline this tick was scheduled for
  std::int64_t wake_us = 0;      // when the loop actually woke
  std::int64_t period_us = 0;
};

// The injected work. All three are called on the loop thread, in order, once per tick, and
// must be RT-safe (no allocation, no blocking).
class TickTask {
 public:
  virtual ~TickTask() = default;
  virtual void read(const TickInfo& info) noexcept = 0;
  virtual void update(const TickInfo& info) noexcept = 0;
  virtual void write(const TickInfo& info) noexcept = 0;
};

struct LoopStats {
  explicit LoopStats(std::int64_t max_us) : wake_latency_us(max_us), compute_us(max_us) {}
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;        // ticks that ended past the next deadline
  std::uint64_t missed_periods = 0;  // deadlines skipped because of overruns
  LatencyHistogram wake_latency_us;
  LatencyHistogram compute_us;
};

class RtLoop {
 public:
  RtLoop(hal::Clock& clock, const LoopConfig& config);

  // Runs on the calling thread. max_ticks 0 = until stop. Stats accumulate across calls.
  void run(TickTask& task, const std::atomic<bool>& stop, std::uint64_t max_ticks = 0) noexcept;

  [[nodiscard]] const LoopStats& stats() const noexcept { return stats_; }
  void reset_stats() noexcept;
  // Safe to read from any thread while run() is going (relaxed counters for monitoring).
  [[nodiscard]] std::uint64_t live_ticks() const noexcept { return live_ticks_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t live_overruns() const noexcept { return live_overruns_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::int64_t period_us() const noexcept { return period_us_; }

 private:
  hal::Clock& clock_;
  std::int64_t period_us_;
  LoopStats stats_;
  std::atomic<std::uint64_t> live_ticks_{0};
  std::atomic<std::uint64_t> live_overruns_{0};
};

// What make_thread_realtime managed to do. Warnings are logged (spdlog) as they happen.
struct RealtimeReport {
  bool sched_fifo = false;
  bool memory_locked = false;
  bool pinned = false;
  bool rt_kernel = false;
  std::string summary() const;
};

// Call on the loop thread before run(): SCHED_FIFO at `priority`, mlockall, CPU pinning,
// stack prefault. Each step that is not permitted (container, no CAP_SYS_NICE/IPC_LOCK,
// qemu) logs a clear warning and the loop continues without it.
RealtimeReport make_thread_realtime(const LoopConfig& config,
                                    std::size_t prefault_stack_bytes = std::size_t{256} * 1024);

// Touches `bytes` of stack so later ticks do not page-fault on it.
void prefault_stack(std::size_t bytes) noexcept;

// True when the file exists and reads "1" (PREEMPT_RT kernels create /sys/kernel/realtime).
bool kernel_is_realtime(const std::string& path = "/sys/kernel/realtime");

}  // namespace grasp::app
