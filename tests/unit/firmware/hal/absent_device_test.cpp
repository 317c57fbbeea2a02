// Absent hardware must give a clear error naming the device, never a crash.
#include <gtest/gtest.h>

#include <filesystem>

#include "grasp/hal/gpiod_servo.hpp"
#include "grasp/hal/libcamera_camera.hpp"
#include "grasp/hal/pca9685.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;

namespace {
bool any_camera_nodes() {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const auto n = e.path().filename().string();
    if (n.rfind("media", 0) == 0 || n.rfind("video", 0) == 0) return true;
  }
  return false;
}
}  // namespace

TEST(AbsentDevice, I2cBusErrorNamesThePathAndHowToEnableIt) {
  auto dev = open_linux_i2c("/dev/i2c-99", 0x40);
  ASSERT_FALSE(dev.ok());
  EXPECT_EQ(dev.error().code, ErrorCode::kNotFound);
  EXPECT_NE(dev.error().message.find("servo: /dev/i2c-99 not found"), std::string::npos);
  EXPECT_NE(dev.error().message.find("dtparam=i2c_arm=on"), std::string::npos);
}

TEST(AbsentDevice, GpioChipErrorNamesThePath) {
  auto lines = open_gpiod_lines("gpiochip99", {17});
  ASSERT_FALSE(lines.ok());
  EXPECT_EQ(lines.error().code, ErrorCode::kNotFound);
  EXPECT_NE(lines.error().message.find("/dev/gpiochip99 not found"), std::string::npos);
  SteadyClock clock;
  auto servo = create_gpiod_servo(clock, {.chip = "/dev/gpiochip99", .line_offsets = {17}});
  ASSERT_FALSE(servo.ok());
  EXPECT_NE(servo.error().message.find("/dev/gpiochip99"), std::string::npos);
}

TEST(AbsentDevice, LibcameraWithNoCameraSaysSo) {
  auto cam = create_libcamera_camera({});
  if (any_camera_nodes()) {
    // A machine with cameras: either one opens, or the error names what failed.
    if (!cam.ok()) {
      EXPECT_NE(cam.error().message.find("camera:"), std::string::npos);
    }
    return;
  }
  ASSERT_FALSE(cam.ok());
  EXPECT_EQ(cam.error().code, ErrorCode::kNotFound);
  EXPECT_NE(cam.error().message.find("no libcamera cameras found"), std::string::npos);
}

TEST(AbsentDevice, LibcameraUnknownIdOrBadBufferCountIsRejected) {
  auto bad = create_libcamera_camera({.buffer_count = 1});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("buffer_count must be in [2, 16]"), std::string::npos);
  auto missing = create_libcamera_camera({.camera_id = "/base/nope"});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("camera"), std::string::npos);
}
