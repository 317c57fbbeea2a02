#pragma once
// Servo calibration per channel (`grasp-fw calibrate-servos`): a person moves one channel at a
// time by its raw pulse and marks what they see --
//   mark min / mark max   the two ends of the channel's safe travel (its pulse limits; stored
//                         sorted, so a reversed servo may mark "min" above "max"),
//   mark neutral          the pulse at actuator value 0 (joint at 0 deg, gantry axis at 0 m,
//                         claw open),
//   reverse               the servo turns the other way (flips the sign of us_per_unit),
// and the result is the config's "actuators" section (control.arm.actuators): each channel's
// pulse_min_us, pulse_max_us, neutral_us and the sign of us_per_unit; the mixing and
// |us_per_unit| stay as the config had them. Channels not marked keep the config's values.
//
// Moves go to the servo tick by tick with at most slew_us_per_tick of change per tick, within
// hal::kMinPulseUs..kMaxPulseUs. The clock is injected (ManualClock in tests). Not RT.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/app/jog.hpp"
#include "grasp/control/arm.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

struct ChannelMarks {
  std::optional<double> min_us;
  std::optional<double> max_us;
  std::optional<double> neutral_us;
  bool reversed = false;
  [[nodiscard]] bool touched() const noexcept { return min_us || max_us || neutral_us || reversed; }
};

class ServoCalibrator {
 public:
  static constexpr double kDefaultStepUs = 10.0;

  // `arm` is the config's arm (actuator names, mixing, the current calibration); the channels
  // start at the pulses of its home pose.
  ServoCalibrator(const control::ArmConfig& arm, hal::ServoOutput& servo, hal::Clock& clock, double rate_hz,
                  double slew_us_per_tick = 10.0);

  Status start();
  // One command (kStep/kSet on a channel, kSelect, kMark, kReverse). The reply is the line the
  // verb prints ("ch 3 gantry_x: 1520 us (2 ticks)", "ch 3 gantry_x: min = 620 us").
  Result<std::string> apply(const JogCommand& command);

  // The actuators after the marks (errors: a channel whose min >= max, or whose neutral is
  // outside [min, max], named).
  Result<control::ArmConfig> calibrated() const;
  // {"control": {"arm": {"actuators": [...]}}}: the section to write or merge.
  Result<nlohmann::json> section() const;
  // One line per channel: name, marks, and "not calibrated (kept from the config)".
  [[nodiscard]] std::string summary() const;

  [[nodiscard]] std::uint32_t selected() const noexcept { return selected_; }
  [[nodiscard]] double pulse_us(std::uint32_t channel) const noexcept { return pulses_[channel]; }
  [[nodiscard]] const ChannelMarks& marks(std::uint32_t channel) const noexcept { return marks_[channel]; }

 private:
  Result<std::uint32_t> channel_of(const std::string& target) const;
  Status move_channel(std::uint32_t channel, double target_us, std::uint32_t& ticks);
  Status write();

  control::ArmConfig arm_;
  hal::ServoOutput& servo_;
  hal::Clock& clock_;
  std::int64_t period_us_;
  double slew_us_;
  std::int64_t next_us_ = 0;
  std::uint32_t selected_ = 0;
  std::array<double, control::kMaxActuators> pulses_{};
  std::array<ChannelMarks, control::kMaxActuators> marks_{};
};

// Replaces (or adds) control.arm.actuators in a whole config file's JSON, keeping every other key.
nlohmann::json merge_actuators(nlohmann::json config, const nlohmann::json& section);

}  // namespace grasp::app
