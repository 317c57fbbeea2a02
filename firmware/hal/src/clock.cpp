#include "grasp/hal/clock.hpp"

#include <cerrno>
#include <ctime>

namespace grasp::hal {

std::int64_t SteadyClock::now_us() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

void SteadyClock::sleep_until_us(std::int64_t deadline_us) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_us / 1'000'000);
  ts.tv_nsec = static_cast<long>((deadline_us % 1'000'000) * 1000);
  // TIMER_ABSTIME: a signal that interrupts the sleep is retried against the same deadline.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void ManualClock::sleep_until_us(std::int64_t deadline_us) noexcept {
  ++sleeps_;
  const std::int64_t target = (deadline_us > now_us_ ? deadline_us : now_us_) + overshoot_us_;
  if (on_sleep_) on_sleep_(now_us_, target);
  if (target > now_us_) now_us_ = target;
}

std::int64_t LockstepClock::now_us() noexcept {
  std::lock_guard lock(mu_);
  return now_us_;
}

void LockstepClock::sleep_until_us(std::int64_t deadline_us) noexcept {
  std::unique_lock lock(mu_);
  if (closed_ || deadline_us <= now_us_) return;
  ++sleepers_;
  if (pending_deadline_us_ < 0 || deadline_us < pending_deadline_us_) pending_deadline_us_ = deadline_us;
  cv_.notify_all();
  cv_.wait(lock, [&] { return closed_ || now_us_ >= deadline_us; });
  --sleepers_;
}

std::int64_t LockstepClock::wait_for_sleeper() noexcept {
  std::unique_lock lock(mu_);
  cv_.wait(lock, [&] { return closed_ || pending_deadline_us_ >= 0; });
  return closed_ ? -1 : pending_deadline_us_;
}

void LockstepClock::advance_to_us(std::int64_t t_us) noexcept {
  std::lock_guard lock(mu_);
  if (t_us > now_us_) now_us_ = t_us;
  if (pending_deadline_us_ >= 0 && pending_deadline_us_ <= now_us_) pending_deadline_us_ = -1;
  cv_.notify_all();
}

void LockstepClock::close() noexcept {
  std::lock_guard lock(mu_);
  closed_ = true;
  cv_.notify_all();
}

}  // namespace grasp::hal
