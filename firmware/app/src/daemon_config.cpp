// The daemon's config file: load_daemon_config, the one parser `run`, `check-config` and `probe`
// share (daemon.hpp), and the effective config as JSON.
#include <algorithm>
#include <cstdlib>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "grasp/app/config.hpp"
#include "grasp/app/daemon.hpp"
#include "grasp/app/safety.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/link/client_config.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::app {
namespace {

Status parse_run_section(const nlohmann::json& j, RunSection& r) {
  if (j.is_object() && j.contains("shutdown_timeout_ms")) {
    return make_error(ErrorCode::kInvalidArgument,
                      "run.shutdown_timeout_ms: no longer used: the shutdown budget is derived from the distance to "
                      "the safe pose and the slew limits, plus run.shutdown_margin_ms; remove the key");
  }
  session::JsonSection s(
      j, "run",
      {"backend", "sim_seed", "telemetry_period_ms", "stats_interval_s", "log_level", "sim_realtime",
       "sim_reply_latency_ms", "sim_reply_timeout_ms", "exit_when_done", "state_dir", "pose_save_interval_ms",
       "start_unknown_slew_fraction", "shutdown_margin_ms", "stop_timeout_ms", "loop_stall_ms", "sim_physics"});
  s.string("backend", 16, r.backend)
      .integer("sim_seed", 0, INT64_MAX, r.sim_seed)
      .integer("telemetry_period_ms", 20, 60'000, r.telemetry_period_ms)
      .integer("stats_interval_s", 0, 86'400, r.stats_interval_s)
      .string("log_level", 16, r.log_level)
      .boolean("sim_realtime", r.sim_realtime)
      .integer("sim_reply_latency_ms", 0, 60'000, r.sim_reply_latency_ms)
      .integer("sim_reply_timeout_ms", 10, 600'000, r.sim_reply_timeout_ms)
      .boolean("exit_when_done", r.exit_when_done)
      .string("state_dir", 4096, r.state_dir)
      .integer("pose_save_interval_ms", 100, 3'600'000, r.pose_save_interval_ms)
      .number("start_unknown_slew_fraction", 0.01, 1.0, r.start_unknown_slew_fraction)
      .integer("shutdown_margin_ms", 0, 60'000, r.shutdown_margin_ms)
      .integer("stop_timeout_ms", 1'000, 3'600'000, r.stop_timeout_ms)
      .integer("loop_stall_ms", 0, 60'000, r.loop_stall_ms)
      .string("sim_physics", 16, r.sim_physics);
  if (auto st = s.status(); !st) return st;
  if (r.sim_physics != "kinematic" && r.sim_physics != "mujoco")
    return make_error(ErrorCode::kInvalidArgument,
                      "run.sim_physics: '" + r.sim_physics + "' is not one of kinematic, mujoco");
  return {};
}

// Rules across run and the arm: the worst shutdown must fit in the unit's stop timeout, and a
// stall must be longer than a tick.
void check_safety(const DaemonConfig& cfg, std::vector<std::string>& errors) {
  const control::ArmModel arm(cfg.fw.control.arm);
  const std::int64_t period = period_us(cfg.fw.loop);
  const std::int64_t move_ticks = worst_shutdown_move_ticks(arm, cfg.fw.control.fsm);
  const std::int64_t move_ms = move_ticks * period / 1000;
  const std::int64_t need_ms = move_ms + cfg.run.shutdown_margin_ms + kShutdownExitAllowanceMs;
  if (need_ms > cfg.run.stop_timeout_ms) {
    errors.push_back(fmt::format(
        "run.stop_timeout_ms: the worst shutdown needs {} ms ({} ms to the safe pose from the farthest joint position "
        "at the slew limits, + run.shutdown_margin_ms {} ms, + {} ms to stop), more than run.stop_timeout_ms {} ms; "
        "raise it together with TimeoutStopSec in grasp-fw.service, or raise the slew limits",
        need_ms, move_ms, cfg.run.shutdown_margin_ms, kShutdownExitAllowanceMs, cfg.run.stop_timeout_ms));
  }
  if (cfg.run.loop_stall_ms > 0 && cfg.run.loop_stall_ms * 1000 < 2 * period) {
    errors.push_back(fmt::format("run.loop_stall_ms: must be 0 (off) or at least two loop periods ({} ms), got {}",
                                 (2 * period + 999) / 1000, cfg.run.loop_stall_ms));
  }
}

bool valid_backend(const std::string& b) { return b == "config" || b == "sim" || b == "replay" || b == "hardware"; }
bool valid_level(const std::string& n) {
  return n == "trace" || n == "debug" || n == "info" || n == "warn" || n == "error" || n == "critical" || n == "off";
}

Result<nlohmann::json> read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, "cannot read the file");
  auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, "not valid JSON");
  if (!j.is_object()) return make_error(ErrorCode::kInvalidArgument, "must be a JSON object");
  return j;
}

// The daemon's own sections are taken out here; the rest (returned) is grasp-fw's (app/config.hpp).
nlohmann::json fw_sections(const nlohmann::json& file, std::vector<std::string>& errors) {
  static constexpr std::string_view kDaemonKeys[] = {"link", "run", "calibration"};
  static constexpr std::string_view kFwKeys[] = {"loop", "servo", "cameras", "jpeg", "control"};
  nlohmann::json fw_j = nlohmann::json::object();
  for (const auto& [key, value] : file.items()) {
    // key is re-bound for the lambda: capturing a structured binding needs C++20 and clang >= 16.
    const auto is = [&key = key](const auto& keys) {
      return std::find(std::begin(keys), std::end(keys), key) != std::end(keys);
    };
    if (is(kFwKeys)) {
      fw_j[key] = value;
    } else if (!is(kDaemonKeys)) {
      errors.push_back(key + ": unknown key (allowed: link, run, calibration, loop, servo, cameras, jpeg, control)");
    }
  }
  return fw_j;
}

void parse_run(const nlohmann::json& file, const RunOptions& o, DaemonConfig& cfg, std::vector<std::string>& errors) {
  const nlohmann::json run_j = file.contains("run") ? file.at("run") : nlohmann::json::object();
  bool run_ok = true;
  if (auto s = parse_run_section(run_j, cfg.run); !s) {
    errors.push_back(s.error().message);
    run_ok = false;
  }
  if (!o.backend.empty()) cfg.run.backend = o.backend;
  if (!o.log_level.empty()) cfg.run.log_level = o.log_level;
  if (o.realtime) cfg.run.sim_realtime = true;
  if (o.exit_when_done) cfg.run.exit_when_done = true;
  if (run_ok && !valid_backend(cfg.run.backend)) {
    errors.push_back("run.backend: must be one of config, sim, replay, hardware, got \"" + cfg.run.backend + "\"");
  }
  if (run_ok && !valid_level(cfg.run.log_level)) {
    errors.push_back("run.log_level: must be one of trace, debug, info, warn, error, critical, off, got \"" +
                     cfg.run.log_level + "\"");
  }
}

void parse_link(const nlohmann::json& file, const RunOptions& o, DaemonConfig& cfg, std::vector<std::string>& errors) {
  // link (flags > environment > file, as documented in docs/DAEMONS.md)
  nlohmann::json link_j = file.contains("link") ? file.at("link") : nlohmann::json::object();
  if (link_j.is_object()) {
    if (!o.host.empty()) link_j["host"] = o.host;
    if (o.port >= 0) link_j["port"] = o.port;
    if (!o.robot_name.empty()) link_j["robot_name"] = o.robot_name;
    if (!o.psk_file.empty()) {
      link_j.erase("psk_hex");
      link_j["psk_file"] = o.psk_file;
    } else if (const char* env = std::getenv("GRASP_LINK_PSK"); env != nullptr && *env != '\0') {
      link_j.erase("psk_file");
      link_j["psk_hex"] = env;
    }
  }
  if (auto l = link::parse_client_config(link_j); l) {
    cfg.link = std::move(*l);
  } else {
    const bool about_key = l.error().message.rfind("link.psk", 0) == 0;
    errors.push_back(l.error().message + (about_key ? " (generate a key with: openssl rand -hex 32)" : ""));
  }
}

void parse_calibration(const nlohmann::json& file, DaemonConfig& cfg, std::vector<std::string>& errors) {
  if (file.contains("calibration")) {
    if (auto c = calib::shelf_calibration_from_json(file.at("calibration")); c) {
      cfg.calibration = *c;
    } else {
      errors.push_back(c.error().message);
    }
  }
}

void parse_fw(const nlohmann::json& fw_j, DaemonConfig& cfg, std::vector<std::string>& errors) {
  // grasp-fw's sections: parse_fw_config stops at its first problem, so on failure each section
  // is parsed alone to report the first problem of every one of them.
  if (auto fw = app::parse_fw_config(fw_j); fw) {
    cfg.fw = std::move(*fw);
  } else {
    const std::size_t before = errors.size();
    for (const auto& [key, value] : fw_j.items()) {
      if (auto one = app::parse_fw_config(nlohmann::json{{key, value}}); !one) errors.push_back(one.error().message);
    }
    if (errors.size() == before) errors.push_back(fw.error().message);  // a rule across sections
  }
}

// The backend named by run.backend overrides the servo and camera backends of the sections.
void apply_backend(DaemonConfig& cfg, std::vector<std::string>& errors) {
  if (errors.empty()) {
    if (cfg.run.backend == "sim") {
      cfg.fw.servo.backend = app::ServoBackend::kSim;
      cfg.fw.effector_camera.backend = app::CameraBackend::kSim;
      if (cfg.fw.shelf_camera.backend != app::CameraBackend::kNone)
        cfg.fw.shelf_camera.backend = app::CameraBackend::kSim;
    } else if (cfg.run.backend == "replay") {
      for (auto* cam : {&cfg.fw.effector_camera, &cfg.fw.shelf_camera}) {
        if (cam->backend != app::CameraBackend::kNone) cam->backend = app::CameraBackend::kReplay;
      }
    } else if (cfg.run.backend == "hardware" && cfg.fw.servo.backend == app::ServoBackend::kSim) {
      errors.push_back("servo.backend: \"sim\" with --backend hardware (run.backend)");
    }
  }
}

// A config that drives real servos must carry both calibrations: without "actuators" the pulses
// are the defaults' guesses for someone else's servos, without "calibration" every place target
// comes from an identity homography. The sim and replay backends need neither.
void require_calibrations(const nlohmann::json& file, const RunOptions& o, const DaemonConfig& cfg,
                          std::vector<std::string>& errors) {
  const bool hardware =
      cfg.run.backend == "hardware" || (cfg.run.backend == "config" && cfg.fw.servo.backend != app::ServoBackend::kSim);
  if (!errors.empty() || !hardware || !o.require_calibrations) return;
  const std::string path = o.config_path.empty() ? std::string("CONFIG") : o.config_path;
  const std::string servos = app::to_json(cfg.fw)["servo"]["backend"].get<std::string>() + " servos";
  const auto* control = file.contains("control") ? &file.at("control") : nullptr;
  const auto* arm =
      control != nullptr && control->is_object() && control->contains("arm") ? &control->at("arm") : nullptr;
  if (arm == nullptr || !arm->is_object() || !arm->contains("actuators")) {
    errors.push_back("control.arm.actuators: missing: the servo calibration is required to drive the " + servos +
                     " (make it with: grasp-fw calibrate-servos " + path + " --merge)");
  }
  if (!file.contains("calibration")) {
    errors.push_back("calibration: missing: the shelf calibration is required to drive the " + servos +
                     " (make it with: grasp-fw calibrate-shelf " + path + " --points POINTS --merge)");
  }
}

}  // namespace

DaemonConfigLoad parse_daemon_config(const nlohmann::json& file, const RunOptions& o) {
  DaemonConfigLoad out;
  auto& errors = out.errors;
  if (!file.is_object()) {
    errors.push_back("config: must be an object, got " + session::show_json(file));
    return out;
  }
  DaemonConfig cfg;
  const nlohmann::json fw_j = fw_sections(file, errors);
  parse_run(file, o, cfg, errors);
  parse_link(file, o, cfg, errors);
  parse_calibration(file, cfg, errors);
  parse_fw(fw_j, cfg, errors);
  apply_backend(cfg, errors);
  require_calibrations(file, o, cfg, errors);
  if (errors.empty()) check_safety(cfg, errors);
  if (!o.sim_result.empty() && cfg.run.backend != "sim") errors.push_back("--sim-result needs --backend sim");
  if (errors.empty()) out.config = std::move(cfg);
  return out;
}

DaemonConfigLoad load_daemon_config(const RunOptions& o) {
  auto j = read_json(o.config_path);
  if (!j) {
    DaemonConfigLoad out;
    out.errors.push_back(j.error().message);
    return out;
  }
  return parse_daemon_config(*j, o);
}

nlohmann::json to_json(const DaemonConfig& c) {
  nlohmann::json j = app::to_json(c.fw);
  j["link"] = to_json(c.link);
  j["calibration"] = calib::to_json(c.calibration);
  j["run"] = {{"backend", c.run.backend},
              {"sim_seed", c.run.sim_seed},
              {"telemetry_period_ms", c.run.telemetry_period_ms},
              {"stats_interval_s", c.run.stats_interval_s},
              {"log_level", c.run.log_level},
              {"sim_realtime", c.run.sim_realtime},
              {"sim_reply_latency_ms", c.run.sim_reply_latency_ms},
              {"sim_reply_timeout_ms", c.run.sim_reply_timeout_ms},
              {"exit_when_done", c.run.exit_when_done},
              {"state_dir", c.run.state_dir},
              {"pose_save_interval_ms", c.run.pose_save_interval_ms},
              {"start_unknown_slew_fraction", c.run.start_unknown_slew_fraction},
              {"shutdown_margin_ms", c.run.shutdown_margin_ms},
              {"stop_timeout_ms", c.run.stop_timeout_ms},
              {"loop_stall_ms", c.run.loop_stall_ms},
              {"sim_physics", c.run.sim_physics}};
  return j;
}

}  // namespace grasp::app
