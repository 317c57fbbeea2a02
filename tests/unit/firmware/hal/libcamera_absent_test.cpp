// libcamera with no camera must give a clear error, never a crash. Separate binary: under
// qemu-user (the aarch64 test run) loading libcamera spins in its static initialisation, so this
// one runs natively only.
//
// libcamera aborts the process (LOG(Camera, Fatal)) on a second CameraManager, so the tests about
// managers and several cameras run their body in a child process (this binary again, with
// --gtest_filter on a DISABLED_ test): an abort there is an exit status the parent test sees, not
// the end of the test run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>

#include <libcamera/camera_manager.h>

#include "grasp/hal/libcamera_camera.hpp"
#include "grasp/testing/child_process.hpp"
#include "grasp/testing/temp_dir.hpp"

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

// Runs one DISABLED_ test of this binary in a child process: its exit code (128 + N for signal N)
// and what it printed.
grasp::testing::ProcessResult run_child_test(const std::string& test) {
  static grasp::testing::TempDir tmp;
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  return grasp::testing::run_process({self, "--gtest_also_run_disabled_tests", "--gtest_filter=" + test},
                                     tmp.path() / (test + ".log"), 60'000);
}

void expect_child_passes(const std::string& test) {
  const auto r = run_child_test(test);
  ASSERT_TRUE(r.exit_code.has_value()) << test << " did not finish:\n" << r.output;
  EXPECT_EQ(*r.exit_code, 0) << test << " exited " << *r.exit_code << (*r.exit_code == 128 + SIGABRT ? " (abort)" : "")
                             << ":\n"
                             << r.output;
  EXPECT_NE(r.output.find("[  PASSED  ] 1 test"), std::string::npos) << r.output;
}

void expect_named_no_camera(const grasp::Result<std::unique_ptr<Camera>>& cam, const std::string& name) {
  ASSERT_FALSE(cam.ok());
  EXPECT_EQ(cam.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(cam.error().message.rfind(name + ": no libcamera cameras found", 0), 0u) << cam.error().message;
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
  auto missing = create_libcamera_camera({.select = {.id = "/base/nope"}});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("camera"), std::string::npos);
}

// The harness itself: libcamera really aborts on a second manager, and the parent sees it.
TEST(LibcameraManager, ASecondManagerAbortsTheProcessAndTheParentSeesIt) {
  const auto r = run_child_test("LibcameraChild.DISABLED_SecondRawManager");
  ASSERT_TRUE(r.exit_code.has_value()) << r.output;
  EXPECT_EQ(*r.exit_code, 128 + SIGABRT) << r.output;
  // 0.0.3 trips over its IPAManager first ("Multiple IPAManager objects are not allowed"); later
  // versions check the CameraManager itself.
  EXPECT_NE(r.output.find("FATAL"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("objects are not allowed"), std::string::npos) << r.output;
}

TEST(LibcameraManager, TwoCameraBackendsInOneProcessGiveNamedErrorsNotAnAbort) {
  expect_child_passes("LibcameraChild.DISABLED_TwoBackendsWhileTheManagerIsHeld");
}

TEST(LibcameraManager, TheManagerIsSharedAndANewOneStartsAfterTheLastHolder) {
  expect_child_passes("LibcameraChild.DISABLED_ManagerIsSharedThenReplaced");
}

TEST(LibcameraManager, ListingWithNoCameraIsAnEmptyListNotAnError) {
  expect_child_passes("LibcameraChild.DISABLED_ListWithNoCamera");
}

// ---- Child bodies (run only through run_child_test) ----

TEST(LibcameraChild, DISABLED_SecondRawManager) {
  auto held = acquire_libcamera_manager();
  ASSERT_TRUE(held.ok()) << held.error().message;
  // What every camera used to do: construct its own manager. libcamera aborts here.
  libcamera::CameraManager second;
  ADD_FAILURE() << "libcamera allowed a second CameraManager";
}

TEST(LibcameraChild, DISABLED_TwoBackendsWhileTheManagerIsHeld) {
  if (any_camera_nodes()) GTEST_SKIP() << "this machine has camera nodes";
  // A holder (as list-cameras or a running camera) keeps the manager alive meanwhile.
  auto held = acquire_libcamera_manager();
  ASSERT_TRUE(held.ok()) << held.error().message;
  expect_named_no_camera(create_libcamera_camera({.name = "camera effector"}), "camera effector");
  expect_named_no_camera(create_libcamera_camera({.name = "camera shelf"}), "camera shelf");
  auto both = create_libcamera_cameras({{.name = "camera effector"}, {.name = "camera shelf", .rotate_180 = true}});
  ASSERT_EQ(both.size(), 2u);
  expect_named_no_camera(both[0], "camera effector");
  expect_named_no_camera(both[1], "camera shelf");
}

TEST(LibcameraChild, DISABLED_ManagerIsSharedThenReplaced) {
  auto a = acquire_libcamera_manager();
  auto b = acquire_libcamera_manager();
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->get(), b->get());
  EXPECT_EQ(a->use_count(), 2);
  a = grasp::make_error(ErrorCode::kInternal, "dropped");
  b = grasp::make_error(ErrorCode::kInternal, "dropped");
  // The old manager is gone: a new one is constructed, which libcamera allows.
  auto c = acquire_libcamera_manager();
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->use_count(), 1);
}

TEST(LibcameraChild, DISABLED_ListWithNoCamera) {
  if (any_camera_nodes()) GTEST_SKIP() << "this machine has camera nodes";
  auto m = acquire_libcamera_manager();
  ASSERT_TRUE(m.ok()) << m.error().message;
  auto list = list_libcamera_cameras(**m);
  ASSERT_TRUE(list.ok()) << list.error().message;
  EXPECT_TRUE(list->empty());
  EXPECT_FALSE(libcamera_version().empty());
}
