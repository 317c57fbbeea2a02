#pragma once
// Jogging the arm by hand: `grasp-fw jog` (one joint or gantry axis at a time) and the per-channel
// moves of `grasp-fw calibrate-servos` (servo_calibration.hpp), from the keyboard or a script.
//
// Command lines (one per line; '#' starts a comment):
//   TARGET+ [STEP]   TARGET- [STEP]   TARGET= VALUE
//       jog: TARGET is yaw, pitch, roll (deg), x, y, z (gantry, mm) or claw (0 open .. 1 closed);
//       the default STEP is 5 deg, 10 mm, 0.1. calibrate-servos: TARGET is a channel number or
//       name (or empty: the selected channel), STEP/VALUE in µs (default step 10 µs).
//   home | pose | record [LABEL] | help | quit
//   calibrate-servos only: ch N|NAME, mark min|max|neutral, reverse, show
//
// Every move goes to the servo backend tick by tick at the loop rate (the clock is injected: a
// hal::ManualClock makes it instant in tests), never faster than the joint's slew limit and
// never outside its limits (a target beyond one is clamped, and the reply says so).
//
// Not RT: this is a tool for a person at the arm; the daemon must not run at the same time.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "grasp/control/arm.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

struct JogCommand {
  enum class Kind : std::uint8_t { kStep, kSet, kHome, kPose, kRecord, kHelp, kQuit, kSelect, kMark, kReverse, kShow };
  Kind kind = Kind::kPose;
  std::string target;           // kStep/kSet: the joint alias or channel; kSelect: the channel
  int sign = 1;                 // kStep: +1 or -1
  std::optional<double> value;  // kStep: the step (default if absent); kSet: the value
  std::string arg;              // kRecord: the label; kMark: min, max or neutral
};

// One line to a command. std::nullopt for a blank or comment-only line; an error names what is
// wrong ("unknown command \"foo\" (try: help)", "mark: must be min, max or neutral, got \"top\"").
Result<std::optional<JogCommand>> parse_jog_command(std::string_view line);

// The help text both verbs print.
std::string jog_help(bool channels);

// One finished move.
struct JogMove {
  control::JointVector pose;  // commanded pose at the end
  std::uint32_t ticks = 0;    // loop ticks the move took
  bool clamped = false;       // the target was beyond a joint limit
  std::string clamp_note;     // e.g. "gantry_x_m clamped to its max 0.6"
};

class Jogger {
 public:
  // `servo` must have arm.actuator_count channels (checked by start()). The first pose is the
  // arm's home pose (no servo reads position back, so the arm moves there at its own speed on
  // the first write: start with the arm near home).
  Jogger(const control::ArmConfig& arm, hal::ServoOutput& servo, hal::Clock& clock, double rate_hz);

  Status start();
  // A joint alias move (kStep / kSet / kHome). Errors: unknown joint, servo write failure.
  Result<JogMove> apply(const JogCommand& command);
  // Moves every joint toward `target` (clamped) under the slew limits.
  Result<JogMove> move_to(const control::JointVector& target);

  [[nodiscard]] const control::JointVector& pose() const noexcept { return pose_; }
  [[nodiscard]] const control::PulseArray& pulses_us() const noexcept { return pulses_; }
  [[nodiscard]] const control::ArmModel& arm() const noexcept { return arm_; }

  // "base_yaw=1500 wrist_a=1500 ..." (the last written pulses, µs).
  [[nodiscard]] std::string pulses_text() const;
  // {"yaw_deg": 0, ..., "claw": 0} of the commanded pose.
  [[nodiscard]] nlohmann::json pose_json() const;

 private:
  Status write(const control::JointVector& q);

  control::ArmModel arm_;
  hal::ServoOutput& servo_;
  hal::Clock& clock_;
  std::int64_t period_us_;
  std::int64_t next_us_ = 0;
  control::JointVector pose_;
  control::PulseArray pulses_{};
};

// The units a person types for a joint alias: the value in the joint's own unit.
// x, y, z are millimetres (stored in metres); the others as the joint.
bool joint_alias(std::string_view alias, control::Joint& joint, double& to_joint_unit, double& default_step);

}  // namespace grasp::app
