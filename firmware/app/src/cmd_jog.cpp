// grasp-fw jog and grasp-fw calibrate-servos: command lines from stdin or --script, each move
// paced by the servo backend's clock, the pulses printed after every move.
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "calibration_verbs.hpp"
#include "cmd_common.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/app/jog.hpp"
#include "grasp/app/servo_calibration.hpp"

namespace grasp::app::verbs {
namespace {

// Feeds each command line to `handle` (which returns false to stop with an error). A script
// stops at its first bad line, naming it; at the keyboard the error is printed and reading goes on.
int read_commands(const JogOptions& o, const std::function<Status(const JogCommand&, bool& quit)>& handle) {
  std::ifstream script;
  if (!o.script.empty()) {
    script.open(o.script);
    if (!script) {
      fmt::print(stderr, "{}: cannot read the file\n", o.script);
      return kExitUsage;
    }
  }
  std::istream& in = o.script.empty() ? std::cin : script;
  const bool interactive = o.script.empty() && isatty(STDIN_FILENO) != 0;
  const std::string where = o.script.empty() ? std::string("stdin") : o.script;
  std::string line;
  std::size_t line_no = 0;
  if (interactive) fmt::print("type help for the commands, quit to end\n");
  while ((interactive && (std::fputs("> ", stdout), std::fflush(stdout), true), std::getline(in, line))) {
    ++line_no;
    auto cmd = parse_jog_command(line);
    Status st = cmd ? Status{} : Status(cmd.error());
    bool quit = false;
    if (st && cmd->has_value()) {
      if (!interactive) fmt::print("{}\n", line);
      st = handle(**cmd, quit);
    }
    if (!st) {
      fmt::print(stderr, "{}:{}: {}\n", where, line_no, st.error().message);
      if (!interactive) return st.error().code == ErrorCode::kIo ? kExitRuntime : kExitUsage;
    }
    if (quit) break;
    std::fflush(stdout);
  }
  return kExitOk;
}

Status append_record(const std::string& path, const nlohmann::json& line) {
  std::ofstream f(path, std::ios::app);
  f << line.dump() << '\n';
  if (!f) return make_error(ErrorCode::kIo, path + ": cannot append");
  return {};
}

std::string move_text(const Jogger& jog, const JogCommand& c, const JogMove& m) {
  std::string what = "home";
  if (c.kind != JogCommand::Kind::kHome) {
    control::Joint j{};
    double scale = 1.0, step = 0.0;
    joint_alias(c.target, j, scale, step);
    const double v = m.pose[static_cast<int>(j)] / scale;
    what = j == control::Joint::kClaw ? fmt::format("claw {:.2f}", v)
                                      : fmt::format("{} {:.1f} {}", c.target, v, scale == 1.0 ? "deg" : "mm");
  }
  return fmt::format("  -> {} ({} ticks){}\n  pulses_us {}\n", what, m.ticks,
                     m.clamped ? ", " + m.clamp_note : std::string(), jog.pulses_text());
}

// The config and servo both verbs work on; an exit code (its message printed) when either fails.
std::optional<int> open_tool(const std::string& path, const std::string& backend, std::optional<ToolConfig>& cfg,
                             std::optional<ToolServo>& ts) {
  auto c = load_tool_config(path, backend);
  if (!c) {
    fmt::print(stderr, "{}\n", c.error().message);
    return kExitUsage;
  }
  auto t = make_tool_servo(*c);
  if (!t) {
    fmt::print(stderr, "servo: {}\n", t.error().message);
    return kExitRuntime;
  }
  cfg = std::move(*c);
  ts = std::move(*t);
  return std::nullopt;
}

}  // namespace

int run_jog(const JogOptions& o) {
  std::optional<ToolConfig> cfg;
  std::optional<ToolServo> ts;
  if (auto rc = open_tool(o.config_path, o.backend, cfg, ts)) return *rc;
  Jogger jog(cfg->fw.control.arm, *ts->servo, *ts->clock, cfg->fw.loop.rate_hz);
  if (auto s = jog.start(); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitRuntime;
  }
  fmt::print("jog: servo {} ({} channels) at the home pose\n  pulses_us {}\n", ts->name, ts->servo->channel_count(),
             jog.pulses_text());
  std::size_t moves = 0, records = 0;
  const int rc = read_commands(o, [&](const JogCommand& c, bool& quit) -> Status {
    using K = JogCommand::Kind;
    switch (c.kind) {
      case K::kQuit:
        quit = true;
        return {};
      case K::kHelp:
        fmt::print("{}", jog_help(false));
        return {};
      case K::kPose:
        fmt::print("  pose {}\n  pulses_us {}\n", jog.pose_json().dump(), jog.pulses_text());
        return {};
      case K::kRecord: {
        if (o.record.empty()) return make_error(ErrorCode::kInvalidArgument, "record: no --record FILE given");
        const std::string label = c.arg.empty() ? fmt::format("p{}", records + 1) : c.arg;
        nlohmann::json pulses = nlohmann::json::array();
        for (std::uint32_t i = 0; i < jog.arm().actuator_count(); ++i)
          pulses.push_back(to_pulse_us(jog.pulses_us()[i]));
        if (auto s = append_record(o.record, {{"label", label}, {"pose", jog.pose_json()}, {"pulses_us", pulses}}); !s)
          return s;
        ++records;
        fmt::print("  recorded {} -> {}\n", label, o.record);
        return {};
      }
      case K::kStep:
      case K::kSet:
      case K::kHome: {
        auto m = jog.apply(c);
        if (!m) return m.error();
        ++moves;
        fmt::print("{}", move_text(jog, c, *m));
        return {};
      }
      default:
        return make_error(ErrorCode::kInvalidArgument, "jog: a calibrate-servos command (try: help)");
    }
  });
  fmt::print("jog: {} moves, {} poses recorded; servo outputs off\n", moves, records);
  return rc;
}

int run_calibrate_servos(const JogOptions& o) {
  if (o.merge && !o.out.empty()) {
    fmt::print(stderr, "calibrate-servos: --out and --merge exclude each other\n");
    return kExitUsage;
  }
  std::optional<ToolConfig> cfg;
  std::optional<ToolServo> ts;
  if (auto rc = open_tool(o.config_path, o.backend, cfg, ts)) return *rc;
  ServoCalibrator cal(cfg->fw.control.arm, *ts->servo, *ts->clock, cfg->fw.loop.rate_hz);
  if (auto s = cal.start(); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitRuntime;
  }
  fmt::print("calibrate-servos: servo {} ({} channels); every channel at its home pulse\n", ts->name,
             ts->servo->channel_count());
  const int rc = read_commands(o, [&](const JogCommand& c, bool& quit) -> Status {
    using K = JogCommand::Kind;
    if (c.kind == K::kQuit) {
      quit = true;
      return {};
    }
    if (c.kind == K::kHelp) {
      fmt::print("{}", jog_help(true));
      return {};
    }
    const bool show = c.kind == K::kPose || c.kind == K::kShow;
    auto r = cal.apply(show ? JogCommand{K::kShow} : c);
    if (!r) return r.error();
    if (show) {
      fmt::print("{}", *r);  // the summary: one indented line per channel
    } else {
      fmt::print("  {}\n", *r);
    }
    return {};
  });
  if (rc != kExitOk) return rc;
  fmt::print("calibration:\n{}", cal.summary());
  auto section = cal.section();
  if (!section) {
    fmt::print(stderr, "calibrate-servos: {}\n", section.error().message);
    return kExitUsage;
  }
  std::string err;
  if (o.merge) {
    if (!rewrite_config(o.config_path, merge_actuators(cfg->file, *section).dump(2) + "\n", err)) {
      fmt::print(stderr, "calibrate-servos: {}\n", err);
      return kExitRuntime;
    }
    fmt::print("merged control.arm.actuators into {} (previous file: {}.bak)\n", o.config_path, o.config_path);
  } else if (!o.out.empty()) {
    if (!write_file_atomic(o.out, section->dump(2) + "\n", err)) {
      fmt::print(stderr, "calibrate-servos: {}\n", err);
      return kExitRuntime;
    }
    fmt::print("wrote control.arm.actuators to {}\n", o.out);
  } else {
    fmt::print("{}\n", section->dump(2));
  }
  return kExitOk;
}

}  // namespace grasp::app::verbs
