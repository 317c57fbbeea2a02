// The bring-up verbs' shared pieces: config loading, the servo backend, file writes, and their
// registration with CLI11.
#include "cmd_common.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "calibration_verbs.hpp"
#include "grasp/app/backends.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/sim_hal.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::app::verbs {

Result<ToolConfig> load_tool_config(const std::string& path, const std::string& backend) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, path + ": cannot read the file");
  ToolConfig t;
  t.file = nlohmann::json::parse(in, nullptr, false);
  if (t.file.is_discarded() || !t.file.is_object())
    return make_error(ErrorCode::kBadJson, path + ": not a JSON object");
  nlohmann::json fw_j = t.file;
  for (const char* daemon_key : {"link", "run", "calibration"}) fw_j.erase(daemon_key);
  auto fw = parse_fw_config(fw_j);
  if (!fw) return make_error(fw.error().code, path + ": " + fw.error().message);
  t.fw = std::move(*fw);
  const auto run = t.file.find("run");
  const bool file_sim = run != t.file.end() && run->is_object() && run->value("backend", "") == "sim";
  t.sim = backend == "sim" || (backend == "config" && (file_sim || t.fw.servo.backend == ServoBackend::kSim));
  if (backend == "hardware" && t.fw.servo.backend == ServoBackend::kSim)
    return make_error(ErrorCode::kInvalidArgument, path + ": servo.backend: \"sim\" with --backend hardware");
  return t;
}

Result<ToolServo> make_tool_servo(const ToolConfig& config) {
  ToolServo s;
  if (config.sim) {
    sim::WorldConfig wc;
    auto world = sim::World::create(wc, sim::Scenario{});
    if (!world) return world.error();
    s.world = std::make_shared<sim::SimWorld>(std::move(*world));
    s.servo = std::make_unique<sim::SimServoOutput>(s.world);
    s.clock = std::make_unique<hal::ManualClock>(0);
    s.name = "sim";
    return s;
  }
  s.clock = std::make_unique<hal::SteadyClock>();
  auto servo = make_hardware_servo(config.fw.servo, *s.clock);
  if (!servo) return servo.error();
  s.servo = std::move(*servo);
  s.name = to_json(config.fw)["servo"]["backend"].get<std::string>();
  return s;
}

bool write_file_atomic(const std::string& path, const std::string& text, std::string& error) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << text;
    f.flush();
    if (!f) {
      error = tmp + ": cannot write";
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    error = path + ": " + ec.message();
    return false;
  }
  return true;
}

bool rewrite_config(const std::string& path, const std::string& text, std::string& error) {
  std::error_code ec;
  std::filesystem::copy_file(path, path + ".bak", std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) {
    error = path + ".bak: " + ec.message();
    return false;
  }
  return write_file_atomic(path, text, error);
}

void add_calibration_verbs(CLI::App& app, CalibrationVerbs& v) {
  auto common = [](CLI::App* sub, JogOptions& o) {
    sub->add_option("config", o.config_path, "JSON config (e.g. /etc/grasp/firmware.json)")->required();
    sub->add_option("--backend", o.backend, "config (default), sim or hardware")
        ->check(CLI::IsMember({"config", "sim", "hardware"}));
    sub->add_option("--script", o.script, "read the commands from this file instead of stdin");
  };
  v.jog = app.add_subcommand("jog", "move one joint or gantry axis by a step (keyboard lines or --script)");
  common(v.jog, v.jog_opts);
  v.jog->add_option("--record", v.jog_opts.record, "append the pose to this file on `record` (JSON lines)");

  v.servos = app.add_subcommand("calibrate-servos",
                                "find each channel's min, max, neutral pulse and direction by jogging; "
                                "writes the actuators section");
  common(v.servos, v.servo_opts);
  v.servos->add_option("--out", v.servo_opts.out, "write {\"control\": {\"arm\": {\"actuators\": ...}}} here");
  v.servos->add_flag("--merge", v.servo_opts.merge, "merge the section into the config file (old one kept as .bak)");

  auto& s = v.shelf_opts;
  v.shelf = app.add_subcommand("calibrate-shelf",
                               "fit the shelf-image -> gantry homography (jogged points or a marker board); "
                               "writes the calibration section");
  v.shelf->add_option("config", s.config_path, "JSON config")->required();
  v.shelf->add_option("--points", s.points, "jogged points: `jog --record` lines with \"pixel\" or \"uv\" added");
  v.shelf->add_option("--image-size", s.image_size, "WxH of the snapshot the pixels are in (default: cameras.shelf)");
  v.shelf->add_option("--image", s.image, "a shelf snapshot (JPEG/PNG) showing the marker board");
  v.shelf->add_option("--board", s.board, "the board layout (JSON: dictionary, fixed_m, markers)");
  v.shelf->add_option("--method", s.method, "auto (RANSAC when built with OpenCV calib3d), ransac or dlt")
      ->check(CLI::IsMember({"auto", "ransac", "dlt"}));
  v.shelf->add_option("--ransac-threshold-mm", s.ransac_threshold_mm, "RANSAC inlier distance on the shelf, mm")
      ->check(CLI::Range(0.1, 1000.0));
  v.shelf->add_option("--out", s.out, "write {\"calibration\": ...} here");
  v.shelf->add_flag("--merge", s.merge, "merge the section into the config file (old one kept as .bak)");
}

int run_calibration_verb(const CalibrationVerbs& v) {
  if (v.jog != nullptr && *v.jog) return run_jog(v.jog_opts);
  if (v.servos != nullptr && *v.servos) return run_calibrate_servos(v.servo_opts);
  if (v.shelf != nullptr && *v.shelf) return run_calibrate_shelf(v.shelf_opts);
  return -1;
}

}  // namespace grasp::app::verbs
