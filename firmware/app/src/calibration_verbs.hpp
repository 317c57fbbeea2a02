#pragma once
// grasp-fw's bring-up verbs: jog, calibrate-servos (cmd_jog.cpp) and calibrate-shelf
// (cmd_calibrate_shelf.cpp). main.cpp registers them with add_calibration_verbs and runs the
// chosen one with run_calibration_verb. Private to the grasp-fw executable.
//
// They read the config file themselves (the servo, cameras and control sections, through
// parse_fw_config): they are what makes the calibration sections, so unlike check-config they
// accept a file without them, and they need no link key.

#include <string>

#include <CLI/CLI.hpp>

namespace grasp::app::verbs {

struct JogOptions {
  std::string config_path;
  std::string backend = "config";  // config, sim or hardware
  std::string script;              // command file; stdin when empty
  std::string record;              // jog: append recorded poses here (JSON lines)
  std::string out;                 // calibrate-servos: write the actuators section here
  bool merge = false;              // calibrate-servos: merge it into the config file
};

struct ShelfOptions {
  std::string config_path;
  std::string points;      // jogged points (JSON lines)
  std::string image;       // a shelf snapshot (JPEG or PNG) with a marker board
  std::string board;       // the board layout (JSON)
  std::string image_size;  // WxH of the snapshot the points' pixels are in
  std::string method = "auto";
  double ransac_threshold_mm = 10.0;
  std::string out;
  bool merge = false;
};

struct CalibrationVerbs {
  CLI::App* jog = nullptr;
  CLI::App* servos = nullptr;
  CLI::App* shelf = nullptr;
  JogOptions jog_opts;
  JogOptions servo_opts;
  ShelfOptions shelf_opts;
};

void add_calibration_verbs(CLI::App& app, CalibrationVerbs& v);
// The chosen verb's exit code, or -1 when none of these was chosen.
int run_calibration_verb(const CalibrationVerbs& v);

int run_jog(const JogOptions& o);
int run_calibrate_servos(const JogOptions& o);
int run_calibrate_shelf(const ShelfOptions& o);

// Shared by the verbs: write `text` to `path` atomically (a temporary file, then rename).
bool write_file_atomic(const std::string& path, const std::string& text, std::string& error);
// The file merged with `update` by `merge` and written back, the old one kept as PATH.bak.
bool rewrite_config(const std::string& path, const std::string& text, std::string& error);

}  // namespace grasp::app::verbs
