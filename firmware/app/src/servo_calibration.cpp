#include "grasp/app/servo_calibration.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "grasp/app/control_tick.hpp"
#include "grasp/control/config.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::app {
namespace {

constexpr double kMinUs = hal::kMinPulseUs;
constexpr double kMaxUs = hal::kMaxPulseUs;

std::string us(double v) { return session::format_number(v); }

}  // namespace

ServoCalibrator::ServoCalibrator(const control::ArmConfig& arm, hal::ServoOutput& servo, hal::Clock& clock,
                                 double rate_hz, double slew_us_per_tick)
    : arm_(arm),
      servo_(servo),
      clock_(clock),
      period_us_(static_cast<std::int64_t>(std::llround(1e6 / rate_hz))),
      slew_us_(slew_us_per_tick) {
  const control::ArmModel model(arm_);
  const control::PulseArray home = model.joints_to_pulses_us(model.home_pose());
  for (std::uint32_t i = 0; i < arm_.actuator_count; ++i) pulses_[i] = std::round(std::clamp(home[i], kMinUs, kMaxUs));
}

Status ServoCalibrator::start() {
  if (servo_.channel_count() != arm_.actuator_count) {
    return make_error(ErrorCode::kInvalidArgument, "calibrate-servos: the config has " +
                                                       std::to_string(arm_.actuator_count) +
                                                       " actuators but the servo backend has " +
                                                       std::to_string(servo_.channel_count()) + " channels");
  }
  if (auto s = servo_.start(); !s) return s;
  next_us_ = clock_.now_us();
  return write();
}

Status ServoCalibrator::write() {
  std::array<std::uint16_t, control::kMaxActuators> p{};
  for (std::uint32_t i = 0; i < arm_.actuator_count; ++i) p[i] = to_pulse_us(pulses_[i]);
  const ErrorCode rc = servo_.write_pulses_us(std::span<const std::uint16_t>(p.data(), arm_.actuator_count));
  if (rc != ErrorCode::kOk) return make_error(rc, "calibrate-servos: the servo backend refused the pulses");
  return {};
}

Status ServoCalibrator::move_channel(std::uint32_t channel, double target_us, std::uint32_t& ticks) {
  const double goal = std::clamp(std::round(target_us), kMinUs, kMaxUs);
  ticks = 0;
  while (pulses_[channel] != goal) {
    const double d = std::clamp(goal - pulses_[channel], -slew_us_, slew_us_);
    pulses_[channel] = std::abs(goal - pulses_[channel]) <= slew_us_ ? goal : pulses_[channel] + d;
    next_us_ += period_us_;
    clock_.sleep_until_us(next_us_);
    if (auto s = write(); !s) return s;
    ++ticks;
  }
  return {};
}

Result<std::uint32_t> ServoCalibrator::channel_of(const std::string& target) const {
  if (target.empty()) return selected_;
  for (std::uint32_t i = 0; i < arm_.actuator_count; ++i)
    if (arm_.actuators[i].name == target) return i;
  char* end = nullptr;
  const long n = std::strtol(target.c_str(), &end, 10);
  if (end == target.c_str() + target.size() && n >= 0 && n < static_cast<long>(arm_.actuator_count))
    return static_cast<std::uint32_t>(n);
  std::string names;
  for (std::uint32_t i = 0; i < arm_.actuator_count; ++i) {
    if (i > 0) names += ", ";
    names += arm_.actuators[i].name;
  }
  return make_error(ErrorCode::kInvalidArgument, "unknown channel \"" + target + "\" (0.." +
                                                     std::to_string(arm_.actuator_count - 1) + " or " + names + ")");
}

Result<std::string> ServoCalibrator::apply(const JogCommand& c) {
  using K = JogCommand::Kind;
  const auto label = [this](std::uint32_t ch) { return fmt::format("ch {} {}", ch, arm_.actuators[ch].name); };
  switch (c.kind) {
    case K::kSelect: {
      auto ch = channel_of(c.target);
      if (!ch) return ch.error();
      selected_ = *ch;
      return fmt::format("{}: selected, at {} us", label(selected_), us(pulses_[selected_]));
    }
    case K::kStep:
    case K::kSet: {
      auto ch = channel_of(c.target);
      if (!ch) return ch.error();
      selected_ = *ch;
      const double want = c.kind == K::kSet ? *c.value : pulses_[*ch] + c.sign * c.value.value_or(kDefaultStepUs);
      std::uint32_t ticks = 0;
      if (auto s = move_channel(*ch, want, ticks); !s) return s.error();
      const bool clamped = std::round(want) != pulses_[*ch];
      return fmt::format("{}: {} us ({} ticks){}", label(*ch), us(pulses_[*ch]), ticks,
                         clamped ? fmt::format(", clamped to [{}, {}]", us(kMinUs), us(kMaxUs)) : "");
    }
    case K::kMark: {
      ChannelMarks& m = marks_[selected_];
      (c.arg == "min" ? m.min_us : c.arg == "max" ? m.max_us : m.neutral_us) = pulses_[selected_];
      return fmt::format("{}: {} = {} us", label(selected_), c.arg, us(pulses_[selected_]));
    }
    case K::kReverse: {
      marks_[selected_].reversed = !marks_[selected_].reversed;
      return fmt::format("{}: direction {}", label(selected_),
                         marks_[selected_].reversed ? "reversed" : "as configured");
    }
    case K::kShow:
      return summary();
    default:
      return make_error(ErrorCode::kInvalidArgument, "calibrate-servos: not a channel command (try: help)");
  }
}

Result<control::ArmConfig> ServoCalibrator::calibrated() const {
  control::ArmConfig out = arm_;
  for (std::uint32_t i = 0; i < arm_.actuator_count; ++i) {
    const ChannelMarks& m = marks_[i];
    control::ActuatorConfig& a = out.actuators[i];
    const double lo = m.min_us.value_or(a.pulse_min_us), hi = m.max_us.value_or(a.pulse_max_us);
    a.pulse_min_us = std::min(lo, hi);
    a.pulse_max_us = std::max(lo, hi);
    if (m.neutral_us) a.neutral_us = *m.neutral_us;
    if (m.reversed) a.us_per_unit = -a.us_per_unit;
    const std::string name = fmt::format("channel {} ({})", i, a.name);
    if (!(a.pulse_min_us < a.pulse_max_us))
      return make_error(ErrorCode::kInvalidArgument,
                        name + ": min and max must differ, got both " + us(a.pulse_min_us) + " us");
    if (a.neutral_us < a.pulse_min_us || a.neutral_us > a.pulse_max_us)
      return make_error(ErrorCode::kInvalidArgument, name + ": neutral " + us(a.neutral_us) + " us is outside [" +
                                                         us(a.pulse_min_us) + ", " + us(a.pulse_max_us) + "]");
  }
  return out;
}

Result<nlohmann::json> ServoCalibrator::section() const {
  auto arm = calibrated();
  if (!arm) return arm.error();
  control::ControlConfig c;
  c.arm = *arm;
  return nlohmann::json{{"control", {{"arm", {{"actuators", control::to_json(c)["arm"]["actuators"]}}}}}};
}

std::string ServoCalibrator::summary() const {
  std::string s;
  for (std::uint32_t i = 0; i < arm_.actuator_count; ++i) {
    const ChannelMarks& m = marks_[i];
    const control::ActuatorConfig& a = arm_.actuators[i];
    s += fmt::format("  ch {} {:<10}", i, a.name);
    if (!m.touched()) {
      s += " not calibrated (kept from the config)\n";
      continue;
    }
    auto show = [](const std::optional<double>& v) { return v ? session::format_number(*v) : std::string("-"); };
    s += fmt::format(" min {} max {} neutral {} us{}\n", show(m.min_us), show(m.max_us), show(m.neutral_us),
                     m.reversed ? ", reversed" : "");
  }
  return s;
}

nlohmann::json merge_actuators(nlohmann::json config, const nlohmann::json& section) {
  if (!config.is_object()) config = nlohmann::json::object();
  nlohmann::json& control = config["control"];
  if (!control.is_object()) control = nlohmann::json::object();
  nlohmann::json& arm = control["arm"];
  if (!arm.is_object()) arm = nlohmann::json::object();
  arm["actuators"] = section.at("control").at("arm").at("actuators");
  return config;
}

}  // namespace grasp::app
