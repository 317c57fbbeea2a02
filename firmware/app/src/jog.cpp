#include "grasp/app/jog.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "grasp/app/control_tick.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::app {
namespace {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::optional<double> number(std::string_view s) {
  const std::string t(trim(s));
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

Result<std::optional<JogCommand>> parse_keyword(std::string_view word, std::string_view rest) {
  using K = JogCommand::Kind;
  JogCommand c;
  const std::string_view arg = trim(rest);
  if (word == "home" || word == "pose" || word == "help" || word == "quit" || word == "exit" || word == "reverse" ||
      word == "show") {
    if (!arg.empty()) return make_error(ErrorCode::kInvalidArgument, std::string(word) + ": takes no argument");
    c.kind = word == "home"      ? K::kHome
             : word == "pose"    ? K::kPose
             : word == "help"    ? K::kHelp
             : word == "reverse" ? K::kReverse
             : word == "show"    ? K::kShow
                                 : K::kQuit;
    return std::optional<JogCommand>(c);
  }
  if (word == "record") {
    c.kind = K::kRecord;
    c.arg = std::string(arg);
    return std::optional<JogCommand>(c);
  }
  if (word == "ch") {
    if (arg.empty()) return make_error(ErrorCode::kInvalidArgument, "ch: needs a channel number or name");
    c.kind = K::kSelect;
    c.target = std::string(arg);
    return std::optional<JogCommand>(c);
  }
  if (word == "mark") {
    if (arg != "min" && arg != "max" && arg != "neutral")
      return make_error(ErrorCode::kInvalidArgument,
                        "mark: must be min, max or neutral, got \"" + std::string(arg) + "\"");
    c.kind = K::kMark;
    c.arg = std::string(arg);
    return std::optional<JogCommand>(c);
  }
  return std::optional<JogCommand>{};
}

}  // namespace

Result<std::optional<JogCommand>> parse_jog_command(std::string_view line) {
  if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
  line = trim(line);
  if (line.empty()) return std::optional<JogCommand>{};
  const auto sp = line.find_first_of(" \t");
  const std::string_view word = line.substr(0, sp);
  auto kw = parse_keyword(word, sp == std::string_view::npos ? std::string_view{} : line.substr(sp));
  if (!kw || kw->has_value()) return kw;

  const auto op = line.find_first_of("+-=");
  if (op == std::string_view::npos)
    return make_error(ErrorCode::kInvalidArgument, "unknown command \"" + std::string(line) + "\" (try: help)");
  JogCommand c;
  c.target = std::string(trim(line.substr(0, op)));
  const std::string_view rest = trim(line.substr(op + 1));
  if (!rest.empty()) {
    c.value = number(rest);
    if (!c.value)
      return make_error(ErrorCode::kInvalidArgument,
                        "\"" + std::string(line) + "\": " + std::string(rest) + " is not a number");
  }
  if (line[op] == '=') {
    if (!c.value) return make_error(ErrorCode::kInvalidArgument, "\"" + std::string(line) + "\": = needs a value");
    c.kind = JogCommand::Kind::kSet;
  } else {
    c.kind = JogCommand::Kind::kStep;
    c.sign = line[op] == '+' ? 1 : -1;
    if (c.value && *c.value < 0.0)
      return make_error(ErrorCode::kInvalidArgument, "\"" + std::string(line) + "\": the step must be positive");
  }
  return std::optional<JogCommand>(c);
}

std::string jog_help(bool channels) {
  std::string h;
  if (channels) {
    h += "  ch N|NAME        select a servo channel (number or actuator name)\n";
    h += "  + [US] / - [US]  move the selected channel's pulse (default 10 us); NAME+ 20 moves channel NAME\n";
    h += "  = US             set the selected channel's pulse\n";
    h += "  mark min|max|neutral  take the current pulse as that channel's limit or neutral\n";
    h += "  reverse          flip the channel's direction (the sign of us_per_unit)\n";
    h += "  show             the calibration so far\n";
  } else {
    h += "  yaw|pitch|roll+ [DEG]  yaw|pitch|roll- [DEG]  (default 5 deg)\n";
    h += "  x|y|z+ [MM]  x|y|z- [MM]   gantry (default 10 mm)     claw+ [F]  claw- [F]  (0 open..1 closed, default "
         "0.1)\n";
    h += "  JOINT= VALUE     go to an absolute value (deg, mm, claw 0..1)\n";
    h += "  home             go to the home pose\n";
    h += "  record [LABEL]   append the pose to the --record file (JSON lines)\n";
  }
  h += "  pose             print the pose and pulses\n";
  h += "  help | quit\n";
  return h;
}

bool joint_alias(std::string_view alias, control::Joint& joint, double& to_joint_unit, double& default_step) {
  using control::Joint;
  struct A {
    std::string_view name;
    Joint j;
    double scale;
    double step;
  };
  static constexpr A kAliases[] = {{"yaw", Joint::kYaw, 1.0, 5.0},     {"pitch", Joint::kPitch, 1.0, 5.0},
                                   {"roll", Joint::kRoll, 1.0, 5.0},   {"x", Joint::kGantryX, 1e-3, 10.0},
                                   {"y", Joint::kGantryY, 1e-3, 10.0}, {"z", Joint::kGantryZ, 1e-3, 10.0},
                                   {"claw", Joint::kClaw, 1.0, 0.1}};
  for (const A& a : kAliases) {
    if (a.name == alias) {
      joint = a.j;
      to_joint_unit = a.scale;
      default_step = a.step;
      return true;
    }
  }
  return false;
}

Jogger::Jogger(const control::ArmConfig& arm, hal::ServoOutput& servo, hal::Clock& clock, double rate_hz)
    : arm_(arm),
      servo_(servo),
      clock_(clock),
      period_us_(static_cast<std::int64_t>(std::llround(1e6 / rate_hz))),
      pose_(arm_.home_pose()) {}

Status Jogger::start() {
  if (servo_.channel_count() != arm_.actuator_count()) {
    return make_error(ErrorCode::kInvalidArgument, "jog: the arm has " + std::to_string(arm_.actuator_count()) +
                                                       " actuators but the servo backend has " +
                                                       std::to_string(servo_.channel_count()) + " channels");
  }
  if (auto s = servo_.start(); !s) return s;
  next_us_ = clock_.now_us();
  return write(pose_);
}

Status Jogger::write(const control::JointVector& q) {
  pulses_ = arm_.joints_to_pulses_us(q);
  std::array<std::uint16_t, control::kMaxActuators> p{};
  const std::size_t n = arm_.actuator_count();
  for (std::size_t i = 0; i < n; ++i) p[i] = to_pulse_us(pulses_[i]);
  const ErrorCode rc = servo_.write_pulses_us(std::span<const std::uint16_t>(p.data(), n));
  if (rc != ErrorCode::kOk) return make_error(rc, "jog: the servo backend refused the pulses");
  return {};
}

Result<JogMove> Jogger::move_to(const control::JointVector& target) {
  JogMove m;
  for (std::size_t j = 0; j < control::kNumJoints; ++j) {
    const auto joint = static_cast<control::Joint>(j);
    const control::JointLimits& l = arm_.limits(joint);
    const double t = target[static_cast<int>(j)];
    if (t < l.min || t > l.max) {
      m.clamped = true;
      m.clamp_note = fmt::format("{} clamped to its {} {}", control::joint_name(joint), t < l.min ? "min" : "max",
                                 session::format_number(t < l.min ? l.min : l.max));
    }
  }
  const control::JointVector goal = arm_.clamp_to_limits(target, pose_);
  // Every joint lands on its goal within (range / slew) ticks; the bound only guards a bug.
  constexpr std::uint32_t kMaxTicks = 10'000'000;
  while (pose_ != goal && m.ticks < kMaxTicks) {
    pose_ = arm_.slew_toward(pose_, goal);
    next_us_ += period_us_;
    clock_.sleep_until_us(next_us_);
    if (auto s = write(pose_); !s) return s.error();
    ++m.ticks;
  }
  m.pose = pose_;
  return m;
}

Result<JogMove> Jogger::apply(const JogCommand& c) {
  using K = JogCommand::Kind;
  if (c.kind == K::kHome) return move_to(arm_.home_pose());
  if (c.kind != K::kStep && c.kind != K::kSet)
    return make_error(ErrorCode::kInvalidArgument, "jog: not a move command");
  control::Joint joint{};
  double scale = 1.0, step = 0.0;
  if (!joint_alias(c.target, joint, scale, step)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "unknown joint \"" + c.target + "\" (one of yaw, pitch, roll, x, y, z, claw)");
  }
  control::JointVector target = pose_;
  const int k = static_cast<int>(joint);
  if (c.kind == K::kSet) {
    target[k] = *c.value * scale;
  } else {
    target[k] += c.sign * c.value.value_or(step) * scale;
  }
  return move_to(target);
}

std::string Jogger::pulses_text() const {
  std::string s;
  for (std::uint32_t i = 0; i < arm_.actuator_count(); ++i) {
    if (!s.empty()) s += ' ';
    s += fmt::format("{}={}", arm_.config().actuators[i].name, to_pulse_us(pulses_[i]));
  }
  return s;
}

nlohmann::json Jogger::pose_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < control::kNumJoints; ++i) {
    const double v = pose_[static_cast<int>(i)];
    // Rounded to 0.1 µm / 1e-7 deg: what a person can set, without binary noise in the file.
    j[std::string(control::joint_name(static_cast<control::Joint>(i)))] = std::round(v * 1e7) / 1e7;
  }
  return j;
}

}  // namespace grasp::app
