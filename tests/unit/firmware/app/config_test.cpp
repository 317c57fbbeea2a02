#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "grasp/app/config.hpp"

using namespace grasp::app;
using nlohmann::json;

namespace {
std::string error_of(const json& j) {
  auto r = parse_fw_config(j);
  return r.ok() ? std::string("(accepted)") : r.error().message;
}
}  // namespace

TEST(FwConfig, EmptyObjectGivesTheDefaults) {
  auto r = parse_fw_config(json::object());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->loop.rate_hz, 50.0);
  EXPECT_EQ(r->servo.backend, ServoBackend::kSim);
  EXPECT_EQ(r->jpeg_quality, 80);
}

TEST(FwConfig, ValuesAreRead) {
  auto r = parse_fw_config(json::parse(R"({
    "loop": {"rate_hz": 250, "rt_priority": 70, "cpu": 1},
    "servo": {"backend": "pca9685", "pca9685": {"bus": "/dev/i2c-3", "address": 65, "osc_hz": 26900000, "channels": 7}},
    "cameras": {"effector": {"backend": "replay", "replay_dir": "/data/run1", "fps": 15, "format": "rgb24"}},
    "jpeg": {"quality": 70}})"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->loop.rate_hz, 250.0);
  EXPECT_EQ(r->loop.cpu, 1);
  EXPECT_EQ(r->servo.backend, ServoBackend::kPca9685);
  EXPECT_EQ(r->servo.pca9685_bus, "/dev/i2c-3");
  EXPECT_EQ(r->servo.pca9685_address, 65);
  EXPECT_EQ(r->servo.pca9685_osc_hz, 26.9e6);
  EXPECT_EQ(r->effector_camera.backend, CameraBackend::kReplay);
  EXPECT_EQ(r->effector_camera.capture.format, grasp::hal::PixelFormat::kRgb24);
  EXPECT_EQ(r->jpeg_quality, 70);
}

TEST(FwConfig, RejectionsNameTheKeyAndTheAllowedRange) {
  EXPECT_EQ(error_of({{"loop", {{"rate_hz", 2000}}}}), "loop.rate_hz: must be in [1, 1000], got 2000");
  EXPECT_EQ(error_of({{"loop", {{"rt_priority", "high"}}}}), "loop.rt_priority: must be an integer, got \"high\"");
  EXPECT_EQ(error_of({{"servo", {{"backend", "pwm"}}}}),
            "servo.backend: must be one of sim, gpiod, sysfs_pwm, pca9685, got \"pwm\"");
  EXPECT_EQ(error_of({{"servo", {{"pca9685", {{"address", 200}}}}}}),
            "servo.pca9685.address: must be in [3, 119], got 200");
  EXPECT_EQ(error_of({{"servo", {{"gpiod", {{"lines", {17, -1}}}}}}}),
            "servo.gpiod.lines[1]: must be in [0, 511], got -1");
  EXPECT_EQ(error_of({{"jpeg", {{"quality", 0}}}}), "jpeg.quality: must be in [1, 100], got 0");
  EXPECT_EQ(error_of({{"cameras", {{"effector", {{"backend", "replay"}}}}}}),
            "cameras.effector.replay_dir: required when backend is \"replay\"");
  EXPECT_EQ(error_of({{"cameras", {{"shelf", {{"fps", 0.5}}}}}}), "cameras.shelf.fps: must be in [1, 120], got 0.5");
  EXPECT_EQ(error_of({{"servo", {{"pca9685", {{"osc_hz", 1e6}}}}}}),
            "servo.pca9685.osc_hz: must be in [20000000, 30000000], got 1000000");
  EXPECT_EQ(error_of({{"servo", {{"sysfs_pwm", {{"channels", {{0, 0}, {0, 64}}}}}}}}),
            "servo.sysfs_pwm.channels[1][1]: must be in [0, 63], got 64");
  EXPECT_EQ(error_of({{"servo", {{"sysfs_pwm", {{"channels", {{0, 0}, {1}}}}}}}}),
            "servo.sysfs_pwm.channels[1]: must be [chip, channel], got [1]");
  EXPECT_EQ(error_of({{"servo", {{"sysfs_pwm", {{"channels", json::array()}}}}}}),
            "servo.sysfs_pwm.channels: must be an array of 1 to 16 [chip, channel] pairs, got []");
}

TEST(FwConfig, UnknownKeysAreErrorsSoTyposCannotPass) {
  EXPECT_EQ(error_of({{"loop", {{"rate", 50}}}}),
            "loop.rate: unknown key (allowed: rate_hz, rt_priority, lock_memory, cpu, histogram_max_us)");
  EXPECT_EQ(error_of({{"servos", json::object()}}),
            "servos: unknown key (allowed: loop, servo, cameras, jpeg, control)");
}

TEST(FwConfig, ControlSectionErrorsArePrefixed) {
  const std::string e = error_of({{"control", {{"controller", {{"alpha", 1.5}}}}}});
  EXPECT_EQ(e.rfind("control.controller.alpha", 0), 0u) << e;
}

TEST(FwConfig, ToJsonRoundTrips) {
  auto a = parse_fw_config(json::parse(R"({"loop": {"rate_hz": 100}, "servo": {"backend": "sysfs_pwm",
      "sysfs_pwm": {"channels": [[0, 0], [1, 1]]}}})"));
  ASSERT_TRUE(a.ok());
  auto b = parse_fw_config(to_json(*a));
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(to_json(*a), to_json(*b));
  EXPECT_EQ(b->servo.sysfs_channels.size(), 2u);
  EXPECT_EQ(b->servo.sysfs_channels[1].chip, 1u);
}

TEST(FwConfig, CameraSelectorsAreReadAndTheOldCameraIdKeyStillWorks) {
  auto r = parse_fw_config(json::parse(R"({"cameras": {
    "effector": {"backend": "libcamera", "camera_id": "/base/soc/i2c0mux/i2c@1/imx219@10"},
    "shelf": {"backend": "libcamera", "camera_model": "Brio 100", "camera_location": "external", "camera_index": 0}}})"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->effector_camera.select.id, "/base/soc/i2c0mux/i2c@1/imx219@10");
  EXPECT_FALSE(r->effector_camera.select.location.has_value());
  EXPECT_EQ(r->effector_camera.select.index, -1);
  EXPECT_EQ(r->shelf_camera.select.model, "Brio 100");
  EXPECT_EQ(r->shelf_camera.select.location, grasp::hal::CameraLocation::kExternal);
  EXPECT_EQ(r->shelf_camera.select.index, 0);
  // The effective config (check-config's output) reads back to the same selectors.
  auto again = parse_fw_config(to_json(*r));
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->effector_camera.select, r->effector_camera.select);
  EXPECT_EQ(again->shelf_camera.select, r->shelf_camera.select);
}

TEST(FwConfig, CameraSelectorRejectionsNameTheKey) {
  EXPECT_EQ(error_of({{"cameras", {{"shelf", {{"camera_location", "left"}}}}}}),
            "cameras.shelf.camera_location: must be one of any, front, back, external, got \"left\"");
  EXPECT_EQ(error_of({{"cameras", {{"shelf", {{"camera_index", 16}}}}}}),
            "cameras.shelf.camera_index: must be in [-1, 15], got 16");
}

TEST(FwConfig, TwoLibcameraCamerasThatMustBeTheSameDeviceAreRefused) {
  const json both_empty = {{"cameras",
                            {{"effector", {{"backend", "libcamera"}, {"camera_id", ""}}},
                             {"shelf", {{"backend", "libcamera"}, {"camera_id", ""}}}}}};
  EXPECT_EQ(error_of(both_empty),
            "cameras.shelf: selects the same camera as cameras.effector (any camera); set camera_id, camera_model, "
            "camera_location or camera_index");
  const json same_id = {{"cameras",
                         {{"effector", {{"backend", "libcamera"}, {"camera_id", "/base/x"}}},
                          {"shelf", {{"backend", "libcamera"}, {"camera_id", "/base/x"}, {"camera_index", 0}}}}}};
  EXPECT_EQ(
      error_of(same_id).rfind("cameras.shelf: selects the same camera as cameras.effector (id '/base/x', index 0)", 0),
      0u)
      << error_of(same_id);
  // Equal selectors on different backends do not compete for a device.
  const json replay_shelf = {
      {"cameras",
       {{"effector", {{"backend", "libcamera"}}}, {"shelf", {{"backend", "replay"}, {"replay_dir", "/data"}}}}}};
  EXPECT_EQ(error_of(replay_shelf), "(accepted)");
}
