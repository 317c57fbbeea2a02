// libcamera with no camera must give a clear error, never a crash. Separate binary: under
// qemu-user (the aarch64 test run) loading libcamera spins in its static initialisation, so this
// one runs natively only.
#include <gtest/gtest.h>

#include <filesystem>

#include "grasp/hal/libcamera_camera.hpp"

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
