#include "grasp/control/arm.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::control {

ArmConfig default_arm_config() {
  ArmConfig a;
  auto set = [&](Joint j, double mn, double mx, double slew, double home, double safe) {
    a.joints[static_cast<std::size_t>(j)] = JointLimits{mn, mx, slew, home, safe};
  };
  // Servo joints: 3°/tick is 150°/s at the default 50 Hz loop.
  set(Joint::kYaw, -90.0, 90.0, 3.0, 0.0, 0.0);
  // ±45° each keeps the differential wrist's m1 = pitch + roll inside ±90°.
  set(Joint::kPitch, -45.0, 45.0, 3.0, 0.0, 0.0);
  set(Joint::kRoll, -45.0, 45.0, 3.0, 0.0, 0.0);
  // Gantry: 2 mm/tick is 0.1 m/s at 50 Hz. Ranges match sim/'s default gantry (table top at
  // z = 0, shelf unit behind the table up to y = 0.65). Safe = raised well above the table.
  set(Joint::kGantryX, 0.0, 0.6, 0.002, 0.3, 0.3);
  set(Joint::kGantryY, -0.1, 0.7, 0.002, 0.2, 0.2);
  set(Joint::kGantryZ, 0.0, 0.75, 0.002, 0.4, 0.6);
  set(Joint::kClaw, 0.0, 1.0, 0.05, 0.0, 0.0);

  auto act = [&](std::uint32_t i, const char* name, std::initializer_list<std::pair<Joint, double>> mix,
                 double neutral_us, double us_per_unit, double min_us, double max_us) {
    ActuatorConfig& c = a.actuators[i];
    c.name = name;
    c.mix.fill(0.0);
    for (const auto& [j, w] : mix) c.mix[static_cast<std::size_t>(j)] = w;
    c.neutral_us = neutral_us;
    c.us_per_unit = us_per_unit;
    c.pulse_min_us = min_us;
    c.pulse_max_us = max_us;
  };
  // Actuator channels follow Joint order, with the wrist pair in place of pitch/roll.
  constexpr double kServoUsPerDeg = 2000.0 / 180.0;  // 500..2500 µs over ±90°
  act(0, "base_yaw", {{Joint::kYaw, 1.0}}, 1500.0, kServoUsPerDeg, 500.0, 2500.0);
  act(1, "wrist_a", {{Joint::kPitch, 1.0}, {Joint::kRoll, 1.0}}, 1500.0, kServoUsPerDeg, 500.0, 2500.0);
  act(2, "wrist_b", {{Joint::kPitch, 1.0}, {Joint::kRoll, -1.0}}, 1500.0, kServoUsPerDeg, 500.0, 2500.0);
  // Gantry axes take 500..2500 µs over their travel (neutral_us = pulse at 0 m).
  act(3, "gantry_x", {{Joint::kGantryX, 1.0}}, 500.0, 2000.0 / 0.6, 500.0, 2500.0);
  act(4, "gantry_y", {{Joint::kGantryY, 1.0}}, 500.0 + 0.1 * 2000.0 / 0.8, 2000.0 / 0.8, 500.0, 2500.0);
  act(5, "gantry_z", {{Joint::kGantryZ, 1.0}}, 500.0, 2000.0 / 0.75, 500.0, 2500.0);
  act(6, "claw", {{Joint::kClaw, 1.0}}, 1000.0, 1000.0, 1000.0, 2000.0);
  a.actuator_count = 7;
  return a;
}

ArmModel::ArmModel(const ArmConfig& cfg) noexcept : cfg_(cfg) {
  mix_.setZero();
  const std::uint32_t n = std::min<std::uint32_t>(cfg_.actuator_count, kMaxActuators);
  cfg_.actuator_count = n;
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < kNumJoints; ++j)
      mix_(static_cast<int>(i), static_cast<int>(j)) = cfg_.actuators[i].mix[j];
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const JointLimits& l = cfg_.joints[j];
    home_[static_cast<int>(j)] = std::clamp(l.home, l.min, l.max);
    safe_[static_cast<int>(j)] = std::clamp(l.safe, l.min, l.max);
  }
}

JointVector ArmModel::clamp_to_limits(const JointVector& q, const JointVector& fallback) const noexcept {
  JointVector out;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const int k = static_cast<int>(j);
    const JointLimits& l = cfg_.joints[j];
    double v = q[k];
    if (!std::isfinite(v)) v = std::isfinite(fallback[k]) ? fallback[k] : home_[k];
    out[k] = std::clamp(v, l.min, l.max);
  }
  return out;
}

JointVector ArmModel::slew_toward(const JointVector& previous, const JointVector& target) const noexcept {
  bool s = false, l = false;
  return slew_toward(previous, target, s, l);
}

JointVector ArmModel::slew_toward(const JointVector& previous, const JointVector& target, bool& slew_limited,
                                  bool& joint_limited) const noexcept {
  JointVector out;
  slew_limited = false;
  joint_limited = false;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const int k = static_cast<int>(j);
    const JointLimits& l = cfg_.joints[j];
    const double prev = std::isfinite(previous[k]) ? std::clamp(previous[k], l.min, l.max) : home_[k];
    double t = target[k];
    if (!std::isfinite(t)) {
      t = prev;
      joint_limited = true;
    } else if (t < l.min || t > l.max) {
      t = std::clamp(t, l.min, l.max);
      joint_limited = true;
    }
    const double d = t - prev;
    double next = t;  // within one step: land exactly on the target
    if (d > l.slew_per_tick) {
      next = prev + l.slew_per_tick;
      slew_limited = true;
    } else if (d < -l.slew_per_tick) {
      next = prev - l.slew_per_tick;
      slew_limited = true;
    }
    // prev ± slew rounds; step back by ulps so the measured step never exceeds the
    // limit even in floating point (at most a couple of iterations).
    while (std::fabs(next - prev) > l.slew_per_tick) next = std::nextafter(next, prev);
    out[k] = std::clamp(next, l.min, l.max);
  }
  return out;
}

Eigen::Matrix<double, static_cast<int>(kMaxActuators), 1> ArmModel::joints_to_actuators(
    const JointVector& q) const noexcept {
  return mix_ * q;
}

PulseArray ArmModel::joints_to_pulses_us(const JointVector& q) const noexcept {
  PulseArray p{};
  const Eigen::Matrix<double, static_cast<int>(kMaxActuators), 1> a = mix_ * q;
  for (std::uint32_t i = 0; i < cfg_.actuator_count; ++i) {
    const ActuatorConfig& c = cfg_.actuators[i];
    double us = c.neutral_us + c.us_per_unit * a[static_cast<int>(i)];
    if (!std::isfinite(us)) us = c.neutral_us;
    p[i] = std::clamp(us, c.pulse_min_us, c.pulse_max_us);
  }
  return p;
}

}  // namespace grasp::control
