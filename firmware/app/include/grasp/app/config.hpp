#pragma once
// grasp-fw's daemon configuration: one JSON file, validated at load (start-up only; parsing
// allocates). An error names the key path and the allowed range, e.g.
//   "loop.rate_hz: must be in [1, 1000], got 2000"
//   "servo.backend: must be one of sim, gpiod, sysfs_pwm, pca9685, got \"pwm\""
// Unknown keys are errors so a typo cannot pass silently. Missing keys keep their defaults.
// The "control" section is parsed by grasp::control::parse_control_config.
// These are grasp-fw's sections of the daemon's config file; the file itself (with the daemon's
// "link", "run" and "calibration" sections) is read by grasp::app::load_daemon_config
// (firmware/link/daemon.hpp), the one parser that run, check-config and probe share.
//
//   { "loop":    { "rate_hz": 50, "rt_priority": 50, "lock_memory": true, "cpu": -1 },
//     "servo":   { "backend": "sim",
//                  "gpiod":     { "chip": "gpiochip0", "lines": [12, 13, 18, 19], "rt_priority": 80 },
//                  "sysfs_pwm": { "root": "/sys/class/pwm", "channels": [[0,0],[0,1]] },
//                  "pca9685":   { "bus": "/dev/i2c-1", "address": 64, "osc_hz": 25000000,
//                                 "pwm_hz": 50, "channels": 4 } },
//     "cameras": { "effector": { "backend": "libcamera", "camera_id": "", "camera_model": "imx219",
//                                "camera_location": "any", "camera_index": -1, "replay_dir": "",
//                                "width": 640, "height": 480, "fps": 15, "format": "yuv420",
//                                "rotate_180": false },
//                  "shelf":    { ... same keys ... } },
//     "jpeg":    { "quality": 80 },
//     "control": { ... see firmware/control ... } }
//
// A libcamera camera is selected by camera_id, camera_model, camera_location (any, front, back,
// external) and camera_index (-1: any), all of which must hold (hal/camera_selection.hpp); empty,
// "any" and -1 leave a criterion out. Two libcamera cameras whose selectors are equal, or name the
// same camera_id, are refused here ("cameras.shelf: selects the same camera as cameras.effector");
// those that differ here but land on one device are refused when they are opened.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/app/rt_loop.hpp"
#include "grasp/control/config.hpp"
#include "grasp/hal/camera.hpp"
#include "grasp/hal/camera_selection.hpp"
#include "grasp/hal/sysfs_pwm.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

enum class ServoBackend : std::uint8_t { kSim, kGpiod, kSysfsPwm, kPca9685 };
enum class CameraBackend : std::uint8_t { kSim, kLibcamera, kReplay, kNone };

struct ServoSettings {
  ServoBackend backend = ServoBackend::kSim;
  std::string gpiod_chip = "gpiochip0";
  std::vector<unsigned> gpiod_lines{12, 13, 18, 19};
  int gpiod_rt_priority = 80;
  std::string sysfs_root = "/sys/class/pwm";
  std::vector<hal::SysfsPwmChannel> sysfs_channels{{0, 0}, {0, 1}};
  std::string pca9685_bus = "/dev/i2c-1";
  std::uint8_t pca9685_address = 0x40;
  double pca9685_osc_hz = 25'000'000.0;
  double pca9685_pwm_hz = 50.0;
  std::uint32_t pca9685_channels = 4;
};

struct CameraSettings {
  CameraBackend backend = CameraBackend::kSim;
  hal::CameraSelector select;  // libcamera: which device (camera_id, camera_model, ...)
  std::string replay_dir;
  hal::CameraConfig capture;
  bool rotate_180 = false;
};

struct FwConfig {
  LoopConfig loop;
  ServoSettings servo;
  CameraSettings effector_camera;
  CameraSettings shelf_camera{CameraBackend::kNone};
  int jpeg_quality = 80;
  control::ControlConfig control;
};

Result<FwConfig> parse_fw_config(const nlohmann::json& j);
nlohmann::json to_json(const FwConfig& config);

}  // namespace grasp::app
