#pragma once
// Linux sysfs hardware PWM (/sys/class/pwm/pwmchipN/pwmM): on a Pi 4, 2 channels after
// dtoverlay=pwm-2chan,pin=12,func=4,pin2=13,func2=4. The root directory is injectable so
// tests run against a temporary tree.
//
// start(): exports each channel if pwmM/ is absent (waiting on the Clock up to 1 s for udev to
// create it), writes duty_cycle 0, period 20000000 ns, enable 1, and keeps duty_cycle open.
// write_pulses_us(): one pwrite of the duty in ns per channel (RT-safe, no allocation).
// stop(): duty 0 and enable 0 (the channel stays exported).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"

namespace grasp::hal {

struct SysfsPwmChannel {
  unsigned chip = 0;
  unsigned channel = 0;
};

struct SysfsPwmOptions {
  std::string root = "/sys/class/pwm";
  std::vector<SysfsPwmChannel> channels{{0, 0}, {0, 1}};
  std::int64_t period_ns = 20'000'000;
  std::int64_t export_timeout_us = 1'000'000;
};

class SysfsPwmServo final : public ServoOutput {
 public:
  // Checks that every pwmchipN exists: "servo: /sys/class/pwm/pwmchip0 not found ...".
  static Result<std::unique_ptr<SysfsPwmServo>> create(Clock& clock, SysfsPwmOptions options);
  ~SysfsPwmServo() override;

  [[nodiscard]] std::size_t channel_count() const noexcept override { return options_.channels.size(); }
  Status start() override;
  ErrorCode write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept override;
  void stop() noexcept override;

 private:
  SysfsPwmServo(Clock& clock, SysfsPwmOptions options) : clock_(clock), options_(std::move(options)) {}
  Clock& clock_;
  SysfsPwmOptions options_;
  std::vector<int> duty_fds_;
  bool started_ = false;
};

}  // namespace grasp::hal
