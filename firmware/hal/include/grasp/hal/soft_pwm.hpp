#pragma once
// Software PWM for hobby servos on plain GPIO lines (libgpiod on a Pi 4, or a fake in tests).
//
// SoftPwmScheduler is the pure timing logic: once per 20 ms frame it raises every active line
// at the frame start and lowers each at start + pulse, in ascending pulse order, sleeping on an
// injected Clock between edges. SoftPwmServo runs it on a dedicated thread (SCHED_FIFO when
// permitted) and implements ServoOutput; new pulses take effect at the next frame boundary, so
// a pulse is never cut short or stretched mid-frame.
// Userspace soft-PWM on a Pi 4 jitters by about 50 µs (~5 % of the servo range); use PCA9685
// or hardware PWM where that matters.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <thread>
#include <vector>

#include "grasp/hal/clock.hpp"
#include "grasp/hal/latest_box.hpp"
#include "grasp/hal/servo.hpp"

namespace grasp::hal {

// One output line. set() is called from the PWM thread only and must not allocate.
class GpioLine {
 public:
  virtual ~GpioLine() = default;
  virtual ErrorCode set(bool high) noexcept = 0;
};

inline constexpr std::size_t kMaxSoftPwmChannels = 16;
using PulseFrame = std::array<std::uint16_t, kMaxSoftPwmChannels>;

class SoftPwmScheduler {
 public:
  // `lines` are borrowed and must outlive the scheduler; at most kMaxSoftPwmChannels.
  SoftPwmScheduler(Clock& clock, std::span<GpioLine* const> lines, std::int64_t frame_period_us = kServoFramePeriodUs);

  // Drives one frame starting at frame_start_us (absolute) and returns when the last falling
  // edge has been written (the caller then sleeps to the next frame). Channels with pulse 0
  // stay low. Returns the number of line writes that failed.
  int run_frame(std::int64_t frame_start_us, const PulseFrame& pulses_us) noexcept;
  // Drives every line low (used on stop).
  void all_low() noexcept;
  [[nodiscard]] std::int64_t frame_period_us() const noexcept { return frame_period_us_; }

 private:
  Clock& clock_;
  std::array<GpioLine*, kMaxSoftPwmChannels> lines_{};
  std::size_t count_ = 0;
  std::int64_t frame_period_us_;
};

struct SoftPwmOptions {
  int rt_priority = 80;  // above the control loop: a late edge is a wrong servo position
  std::int64_t frame_period_us = kServoFramePeriodUs;
};

class SoftPwmServo final : public ServoOutput {
 public:
  // Takes ownership of the lines. The clock is borrowed (SteadyClock on hardware).
  static Result<std::unique_ptr<SoftPwmServo>> create(Clock& clock, std::vector<std::unique_ptr<GpioLine>> lines,
                                                      SoftPwmOptions options = {});
  ~SoftPwmServo() override;

  [[nodiscard]] std::size_t channel_count() const noexcept override { return lines_.size(); }
  Status start() override;
  ErrorCode write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept override;
  void stop() noexcept override;

  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t line_errors() const noexcept { return line_errors_.load(std::memory_order_relaxed); }

 private:
  SoftPwmServo(Clock& clock, std::vector<std::unique_ptr<GpioLine>> lines, SoftPwmOptions options);
  void thread_main() noexcept;

  Clock& clock_;
  std::vector<std::unique_ptr<GpioLine>> lines_;
  std::vector<GpioLine*> raw_lines_;
  SoftPwmOptions options_;
  SoftPwmScheduler scheduler_;
  LatestBox<PulseFrame> pulses_;
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> line_errors_{0};
  std::thread thread_;
};

}  // namespace grasp::hal
