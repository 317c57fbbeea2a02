#pragma once
// Time source for the firmware. Everything that waits or timestamps goes through a Clock so
// tests and the simulator can replace wall time.
//
// Lifecycle: none -- a Clock is usable as soon as it is constructed and must outlive its users.
// RT-safety: SteadyClock::now_us/sleep_until_us are RT-safe (vDSO clock_gettime, clock_nanosleep).
// ManualClock is RT-safe only in the sense that it never allocates; it is single-threaded.
// LockstepClock takes a mutex and is meant for the simulator, never for hardware.
//
// All times are microseconds on the clock's own monotonic timeline (SteadyClock: CLOCK_MONOTONIC).

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>

namespace grasp::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  // Current time in µs. Monotonic, never goes backwards.
  [[nodiscard]] virtual std::int64_t now_us() noexcept = 0;
  // Block until now_us() >= deadline_us (absolute). Returns at once if the deadline has passed.
  virtual void sleep_until_us(std::int64_t deadline_us) noexcept = 0;
};

// CLOCK_MONOTONIC + clock_nanosleep(TIMER_ABSTIME): an absolute deadline does not drift with
// the time spent computing between sleeps, and EINTR is retried.
class SteadyClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_us() noexcept override;
  void sleep_until_us(std::int64_t deadline_us) noexcept override;
};

// Single-threaded test clock: sleep_until_us jumps time forward to the deadline instantly
// (plus an optional injected wake-up overshoot), so a 10 s loop runs in microseconds.
// on_sleep (optional) is called with (from_us, to_us) before time moves: a test or the
// simulator steps its world there, in the loop's own thread (lockstep, faster than real time).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::int64_t start_us = 0) noexcept : now_us_(start_us) {}
  [[nodiscard]] std::int64_t now_us() noexcept override { return now_us_; }
  void sleep_until_us(std::int64_t deadline_us) noexcept override;

  void advance_us(std::int64_t delta_us) noexcept {
    if (delta_us > 0) now_us_ += delta_us;
  }
  void set_us(std::int64_t t_us) noexcept {
    if (t_us > now_us_) now_us_ = t_us;
  }
  // Every sleep wakes this many µs late (models scheduler latency in tests).
  void set_sleep_overshoot_us(std::int64_t overshoot_us) noexcept { overshoot_us_ = overshoot_us; }
  void set_on_sleep(std::function<void(std::int64_t from_us, std::int64_t to_us)> hook) { on_sleep_ = std::move(hook); }
  [[nodiscard]] std::uint64_t sleep_count() const noexcept { return sleeps_; }

 private:
  std::int64_t now_us_;
  std::int64_t overshoot_us_ = 0;
  std::uint64_t sleeps_ = 0;
  std::function<void(std::int64_t, std::int64_t)> on_sleep_;
};

// Two-thread lockstep clock for the simulator: the loop thread sleeps in sleep_until_us and
// stays blocked until the stepping thread moves time past its deadline. The stepper does
//   while (auto d = clock.wait_for_sleeper()) { world.step_to(*d); clock.advance_to_us(*d); }
// so the simulation runs as fast as the CPU allows and the loop never sees time pass while it
// is computing unless the stepper says so. close() releases every sleeper (shutdown).
class LockstepClock final : public Clock {
 public:
  explicit LockstepClock(std::int64_t start_us = 0) noexcept : now_us_(start_us) {}
  [[nodiscard]] std::int64_t now_us() noexcept override;
  void sleep_until_us(std::int64_t deadline_us) noexcept override;

  // Stepper side. Blocks until some thread sleeps; returns the earliest pending deadline, or
  // -1 once the clock is closed.
  [[nodiscard]] std::int64_t wait_for_sleeper() noexcept;
  // Move time forward (never backwards) and wake sleepers whose deadline has passed.
  void advance_to_us(std::int64_t t_us) noexcept;
  void close() noexcept;

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::int64_t now_us_;
  std::int64_t pending_deadline_us_ = -1;  // earliest deadline of a blocked sleeper, -1 = none
  int sleepers_ = 0;
  bool closed_ = false;
};

}  // namespace grasp::hal
