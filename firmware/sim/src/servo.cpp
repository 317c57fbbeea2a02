#include "grasp/sim/servo.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace grasp::sim {

Status ActuatorSpec::validate() const {
  auto bad = [&](const char* key, const std::string& why) {
    return make_error(ErrorCode::kInvalidArgument, "actuator '" + name + "': " + key + " " + why);
  };
  if (!(pulse_min_us > 0.0) || !(pulse_max_us > pulse_min_us) || pulse_max_us > 20000.0)
    return bad("pulse_min_us/pulse_max_us", "must satisfy 0 < min < max <= 20000 us");
  if (!(us_per_unit != 0.0) || !std::isfinite(us_per_unit)) return bad("us_per_unit", "must be finite and non-zero");
  if (!(value_max > value_min)) return bad("value_min/value_max", "must satisfy min < max");
  if (!(pulse_step_us >= 0.0) || pulse_step_us > 100.0) return bad("pulse_step_us", "must be in [0, 100] us");
  if (!(max_speed > 0.0)) return bad("max_speed", "must be > 0");
  if (!(tau_s >= 0.0) || tau_s > 10.0) return bad("tau_s", "must be in [0, 10] s");
  if (!(deadzone >= 0.0)) return bad("deadzone", "must be >= 0");
  if (!(backlash >= 0.0)) return bad("backlash", "must be >= 0");
  return {};
}

ActuatorSpec ActuatorSpec::hobby_servo(std::string name) {
  ActuatorSpec s;
  s.name = std::move(name);
  return s;
}

ActuatorSpec ActuatorSpec::gantry_axis(std::string name, double lo_m, double hi_m, double speed_m_per_s) {
  ActuatorSpec s;
  s.name = std::move(name);
  s.us_per_unit = 2000.0 / (hi_m - lo_m);
  s.neutral_us = 500.0 - lo_m * s.us_per_unit;
  s.value_min = lo_m;
  s.value_max = hi_m;
  s.max_speed = speed_m_per_s;
  s.tau_s = 0.0;
  s.deadzone = 0.0;
  s.backlash = 0.0;
  s.initial_value = 0.5 * (lo_m + hi_m);
  return s;
}

ActuatorSpec ActuatorSpec::claw_servo(std::string name) {
  ActuatorSpec s;
  s.name = std::move(name);
  s.neutral_us = 1000.0;
  s.us_per_unit = 1000.0;
  s.value_min = 0.0;
  s.value_max = 1.0;
  s.max_speed = 2.0;
  s.tau_s = 0.05;
  s.deadzone = 0.003;
  s.backlash = 0.005;
  return s;
}

ServoModel::ServoModel(const ActuatorSpec& spec) : spec_(spec) { reset(spec.initial_value); }

double ServoModel::pulse_to_value(double pulse_us) const noexcept {
  const double p = std::clamp(pulse_us, spec_.pulse_min_us, spec_.pulse_max_us);
  return std::clamp((p - spec_.neutral_us) / spec_.us_per_unit, spec_.value_min, spec_.value_max);
}

double ServoModel::value_to_pulse(double value) const noexcept {
  return std::clamp(spec_.neutral_us + spec_.us_per_unit * value, spec_.pulse_min_us, spec_.pulse_max_us);
}

void ServoModel::command_pulse_us(double pulse_us) noexcept {
  if (!std::isfinite(pulse_us)) return;  // a NaN pulse is not a command; hold the last one
  double q = pulse_us;
  if (spec_.pulse_step_us > 0.0) q = std::round(pulse_us / spec_.pulse_step_us) * spec_.pulse_step_us;
  pulse_q_us_ = q;
  target_ = pulse_to_value(q);
}

void ServoModel::command_value(double value) noexcept {
  if (!std::isfinite(value)) return;
  target_ = std::clamp(value, spec_.value_min, spec_.value_max);
  pulse_q_us_ = value_to_pulse(target_);
}

void ServoModel::reset(double value) noexcept {
  const double v = std::clamp(value, spec_.value_min, spec_.value_max);
  target_ = motor_ = output_ = v;
  pulse_q_us_ = value_to_pulse(v);
}

void ServoModel::step(double dt_s) noexcept {
  if (!(dt_s > 0.0)) return;
  const double err = target_ - motor_;
  if (std::abs(err) > spec_.deadzone) {
    double v = spec_.tau_s > 0.0 ? err / spec_.tau_s : std::copysign(spec_.max_speed, err);
    v = std::clamp(v, -spec_.max_speed, spec_.max_speed);
    double move = v * dt_s;
    if (std::abs(move) > std::abs(err)) move = err;  // never overshoot
    // The lag's exponential tail would creep forever; the dead band is what stops a
    // real servo, so stop there too (the motor rests within `deadzone` of the target).
    motor_ += move;
  }
  const double half = 0.5 * spec_.backlash;
  if (motor_ - output_ > half)
    output_ = motor_ - half;
  else if (output_ - motor_ > half)
    output_ = motor_ + half;
}

}  // namespace grasp::sim
