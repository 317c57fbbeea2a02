#pragma once
// Arm model: joint limits, per-tick slew limits, home/safe poses, and the joint ->
// actuator mixing (Eigen) down to servo pulse widths.
//
// Mixing: actuator value a = M · q, with q the JointVector and M (n_actuators x 7) from
// config. The differential wrist is two rows: m1 = pitch + roll, m2 = pitch - roll.
// Pulse: pulse_us_i = neutral_us_i + us_per_unit_i · a_i, clamped to
// [pulse_min_us_i, pulse_max_us_i] whatever q is (NaN gives neutral_us clamped).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "grasp/control/types.hpp"

namespace grasp::control {

inline constexpr std::size_t kMaxActuators = 8;

struct JointLimits {
  double min = 0.0;
  double max = 0.0;
  double slew_per_tick = 0.0;  // largest |change| of the commanded value per tick, > 0
  double home = 0.0;           // pose after DONE / stop
  double safe = 0.0;           // pose on FAULT and after hold_timeout (claw: see TaskController)
};

struct ActuatorConfig {
  std::string name;                      // e.g. "wrist_a"; start-up only, not used per tick
  std::array<double, kNumJoints> mix{};  // row of M, per joint
  double neutral_us = 1500.0;            // pulse at actuator value 0
  double us_per_unit = 0.0;              // µs per actuator unit (deg, m or claw [0,1])
  double pulse_min_us = 500.0;
  double pulse_max_us = 2500.0;
};

struct ArmConfig {
  std::array<JointLimits, kNumJoints> joints{};
  std::array<ActuatorConfig, kMaxActuators> actuators{};
  std::uint32_t actuator_count = 0;
};

// The default 3-DOF differential claw arm on an x/y/z gantry (see default_config.json).
ArmConfig default_arm_config();

using PulseArray = std::array<double, kMaxActuators>;  // µs, first actuator_count used

class ArmModel {
 public:
  explicit ArmModel(const ArmConfig& cfg) noexcept;

  // RT-safe. Clamp every joint to [min, max]; a non-finite value becomes `fallback`'s
  // value for that joint (itself clamped).
  [[nodiscard]] JointVector clamp_to_limits(const JointVector& q, const JointVector& fallback) const noexcept;

  // RT-safe. The next commanded pose: move from `previous` toward `target` by at most
  // slew_per_tick per joint, then clamp to limits. `previous` is assumed inside limits
  // (the output of an earlier call), so the result is within both limits and slew.
  [[nodiscard]] JointVector slew_toward(const JointVector& previous, const JointVector& target) const noexcept;
  // RT-safe. Same, and reports whether any joint was cut by its slew limit or had its
  // target clamped to a joint limit (or replaced because it was non-finite).
  [[nodiscard]] JointVector slew_toward(const JointVector& previous, const JointVector& target, bool& slew_limited,
                                        bool& joint_limited) const noexcept;

  // RT-safe. a = M · q.
  [[nodiscard]] Eigen::Matrix<double, static_cast<int>(kMaxActuators), 1> joints_to_actuators(
      const JointVector& q) const noexcept;

  // RT-safe. Mix, scale and clamp to each actuator's pulse range.
  [[nodiscard]] PulseArray joints_to_pulses_us(const JointVector& q) const noexcept;

  [[nodiscard]] JointVector home_pose() const noexcept { return home_; }
  [[nodiscard]] JointVector safe_pose() const noexcept { return safe_; }
  [[nodiscard]] const JointLimits& limits(Joint j) const noexcept { return cfg_.joints[static_cast<std::size_t>(j)]; }
  [[nodiscard]] const ArmConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const Eigen::Matrix<double, static_cast<int>(kMaxActuators), static_cast<int>(kNumJoints)>& mixing()
      const noexcept {
    return mix_;
  }
  [[nodiscard]] std::uint32_t actuator_count() const noexcept { return cfg_.actuator_count; }

 private:
  ArmConfig cfg_;
  Eigen::Matrix<double, static_cast<int>(kMaxActuators), static_cast<int>(kNumJoints)> mix_;
  JointVector home_;
  JointVector safe_;
};

}  // namespace grasp::control
