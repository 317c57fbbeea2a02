#pragma once
// A ServoOutput in front of the real one that another thread can switch off while the loop is
// stalled, without a lock on the loop's side.
//
// Lifecycle: OutputGate(inner) -> start() -> the loop thread's write_pulses_us() -> (any non-RT
// thread) disable() -> stop(). write_pulses_us is RT-safe: one compare-and-swap around the inner
// write. disable() waits (up to wait_us, polling each millisecond) until no write is in flight,
// closes the gate for good and sends the inner servo "no pulse" on every channel, so hobby
// servos go limp and a PCA9685 stops repeating the last pulses. Writes after that return kIo
// (the controller latches FaultCode::kServo). If the loop is stuck inside an inner write (a hung
// bus), disable() gives up and returns false: two threads on one bus driver would be worse;
// the systemd watchdog, no longer fed, then kills the process.

#include <atomic>
#include <cstdint>

#include "grasp/hal/servo.hpp"

namespace grasp::app {

class OutputGate final : public hal::ServoOutput {
 public:
  explicit OutputGate(hal::ServoOutput& inner) noexcept : inner_(inner) {}

  [[nodiscard]] std::size_t channel_count() const noexcept override { return inner_.channel_count(); }
  Status start() override { return inner_.start(); }
  ErrorCode write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept override;
  void stop() noexcept override { inner_.stop(); }

  // Not RT. True when the outputs were switched off (now or earlier).
  bool disable(std::int64_t wait_us = 100'000) noexcept;
  [[nodiscard]] bool disabled() const noexcept { return state_.load(std::memory_order_acquire) == kDisabled; }

 private:
  enum : int { kIdle = 0, kWriting = 1, kDisabled = 2 };
  hal::ServoOutput& inner_;
  std::atomic<int> state_{kIdle};
};

}  // namespace grasp::app
