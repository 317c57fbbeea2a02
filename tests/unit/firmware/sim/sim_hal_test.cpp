#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <thread>

#include "grasp/hal/clock.hpp"
#include "grasp/sim/sim_hal.hpp"

namespace grasp::sim {
namespace {

std::shared_ptr<SimWorld> make_world() {
  WorldConfig cfg;
  cfg.effector = {64, 48, 62.2};
  cfg.shelf_camera = {64, 48, 58.0};
  Scenario sc;
  sc.objects = {{"blue block", 0.30, 0.20, 0.0}};
  sc.arm_start = pose_for_claw(cfg.arm.geometry, Eigen::Vector3d(0.30, 0.20, 0.0225), 0.0, 45.0, 0.0, 0.0);
  auto w = World::create(cfg, sc);
  EXPECT_TRUE(w.ok());
  return std::make_shared<SimWorld>(std::move(*w));
}

TEST(SimServoOutput, RejectsBadPulseArraysLikeTheRealBackends) {
  auto world = make_world();
  SimServoOutput out(world);
  ASSERT_EQ(out.channel_count(), 7u);
  ASSERT_TRUE(out.start().ok());
  std::array<std::uint16_t, 6> short_array{};
  EXPECT_EQ(out.write_pulses_us(short_array), ErrorCode::kInvalidArgument);
  std::array<std::uint16_t, 7> bad = {1500, 1500, 1500, 1500, 1500, 1500, 3000};
  EXPECT_EQ(out.write_pulses_us(bad), ErrorCode::kInvalidArgument);
  EXPECT_EQ(out.writes(), 0u);
}

TEST(SimServoOutput, PulsesDriveTheArmThroughTheServoDynamics) {
  auto world = make_world();
  SimServoOutput out(world);
  ASSERT_TRUE(out.start().ok());
  const double yaw0 = world->with([](World& w) { return w.joints().yaw_deg; });
  // Channel 0 is yaw: 1500 + 30 deg * 11.11 us/deg.
  std::array<std::uint16_t, 7> p = {1833, 0, 0, 0, 0, 0, 0};  // zeros: the others hold
  ASSERT_EQ(out.write_pulses_us(p), ErrorCode::kOk);
  world->step(20'000);
  const double yaw_mid = world->with([](World& w) { return w.joints().yaw_deg; });
  EXPECT_GT(yaw_mid, yaw0);
  EXPECT_LT(yaw_mid, 29.0);  // lag and speed limit: not there in one tick
  world->step(1'000'000);
  // Hand check: 1833 us quantizes to 375 PCA9685 steps = 1831.05 us = 29.795 deg; the motor
  // stops inside the 0.3 deg dead band and the shaft trails by half the 0.5 deg play.
  const double target = (375 * 20000.0 / 4096.0 - 1500.0) * 90.0 / 1000.0;
  const double yaw = world->with([](World& w) { return w.joints().yaw_deg; });
  EXPECT_LE(yaw, target);
  EXPECT_GE(yaw, target - 0.3 - 0.25 - 1e-9);
}

TEST(SimCamera, DeliversFramesAtTheConfiguredRateInWorldTime) {
  auto world = make_world();
  SimCamera cam(world, CameraId::kEffector);
  auto applied = cam.configure({64, 48, hal::PixelFormat::kRgb24, 25.0});
  ASSERT_TRUE(applied.ok());
  ASSERT_TRUE(cam.start().ok());
  auto f0 = cam.next_frame(0);
  ASSERT_TRUE(f0.ok());
  EXPECT_EQ(f0->capture_time_us, 0);
  EXPECT_EQ(f0->width, 64u);
  cam.release(*f0);
  // The world has not moved: the next frame (t = 40 ms) is not due.
  auto none = cam.next_frame(0);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::kTimeout);
  world->step(40'000);
  auto f1 = cam.next_frame(0);
  ASSERT_TRUE(f1.ok());
  EXPECT_EQ(f1->capture_time_us, 40'000);
  EXPECT_EQ(f1->sequence, 1u);
  cam.release(*f1);
}

TEST(SimCamera, WaitingCaptureThreadWakesWhenTheWorldSteps) {
  auto world = make_world();
  SimCamera cam(world, CameraId::kShelf);
  ASSERT_TRUE(cam.configure({64, 48, hal::PixelFormat::kRgb24, 50.0}).ok());
  ASSERT_TRUE(cam.start().ok());
  auto f0 = cam.next_frame(0);
  ASSERT_TRUE(f0.ok());
  cam.release(*f0);
  std::thread stepper([&] { world->step(20'000); });
  auto f1 = cam.next_frame(10'000'000);  // generous wall timeout; returns as soon as stepped
  stepper.join();
  ASSERT_TRUE(f1.ok());
  EXPECT_EQ(f1->capture_time_us, 20'000);
}

TEST(SimCamera, Yuv420HasEvenSizeAndPlaneLayout) {
  auto world = make_world();
  SimCamera cam(world, CameraId::kEffector);
  auto applied = cam.configure({65, 49, hal::PixelFormat::kYuv420, 30.0});
  ASSERT_TRUE(applied.ok());
  EXPECT_EQ(applied->width, 64u);
  EXPECT_EQ(applied->height, 48u);
  ASSERT_TRUE(cam.start().ok());
  auto f = cam.capture_now();
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->strides_bytes[0], 64u);
  EXPECT_EQ(f->strides_bytes[1], 32u);
  EXPECT_EQ(f->planes[1] - f->planes[0], 64 * 48);
  EXPECT_EQ(f->planes[2] - f->planes[1], 32 * 24);
  cam.release(*f);
}

TEST(SimCamera, BgrSwapsChannelsOfTheRgbRender) {
  auto world = make_world();
  SimCamera rgb(world, CameraId::kEffector), bgr(world, CameraId::kEffector);
  ASSERT_TRUE(rgb.configure({64, 48, hal::PixelFormat::kRgb24, 30.0}).ok());
  ASSERT_TRUE(bgr.configure({64, 48, hal::PixelFormat::kBgr24, 30.0}).ok());
  ASSERT_TRUE(rgb.start().ok());
  ASSERT_TRUE(bgr.start().ok());
  auto a = rgb.capture_now();
  auto b = bgr.capture_now();
  ASSERT_TRUE(a.ok() && b.ok());
  for (std::size_t i = 0; i < std::size_t{64} * 48; i += 97) {
    EXPECT_EQ(a->planes[0][3 * i], b->planes[0][3 * i + 2]);
    EXPECT_EQ(a->planes[0][3 * i + 2], b->planes[0][3 * i]);
  }
}

TEST(SimCamera, HeldBuffersRunOutAndDropsAreCounted) {
  auto world = make_world();
  SimCamera cam(world, CameraId::kEffector);
  ASSERT_TRUE(cam.configure({32, 24, hal::PixelFormat::kRgb24, 30.0}).ok());
  ASSERT_TRUE(cam.start().ok());
  std::vector<hal::FrameView> held;
  for (std::uint32_t i = 0; i < SimCamera::kSlots; ++i) {
    auto f = cam.capture_now();
    ASSERT_TRUE(f.ok());
    held.push_back(*f);
  }
  auto extra = cam.capture_now();
  ASSERT_FALSE(extra.ok());
  EXPECT_EQ(cam.dropped(), 1u);
  cam.release(held[0]);
  EXPECT_TRUE(cam.capture_now().ok());
}

TEST(SimCamera, GroundTruthComesWithTheFrame) {
  auto world = make_world();
  SimCamera cam(world, CameraId::kEffector);
  ASSERT_TRUE(cam.configure({64, 48, hal::PixelFormat::kRgb24, 30.0}).ok());
  ASSERT_TRUE(cam.start().ok());
  auto f = cam.capture_now();
  ASSERT_TRUE(f.ok());
  const auto gt = cam.ground_truth(*f);
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_NEAR(gt[0].visible_box.cx, 0.5, 0.05);
  cam.release(*f);
  EXPECT_TRUE(cam.ground_truth(*f).empty());
}

TEST(SimCamera, LockstepClockDrivesWorldAndLoopTogether) {
  auto world = make_world();
  hal::LockstepClock clock(0);
  SimServoOutput out(world);
  ASSERT_TRUE(out.start().ok());
  std::thread loop([&] {
    std::array<std::uint16_t, 7> p = {1600, 0, 0, 0, 0, 0, 0};
    std::int64_t next = 0;
    for (int tick = 0; tick < 50; ++tick) {
      (void)out.write_pulses_us(p);
      next += 20'000;
      clock.sleep_until_us(next);
    }
    clock.close();
  });
  for (std::int64_t d; (d = clock.wait_for_sleeper()) >= 0;) {
    world->step_to(d);
    clock.advance_to_us(d);
  }
  loop.join();
  EXPECT_EQ(world->now_us(), 1'000'000);
  EXPECT_EQ(out.writes(), 50u);
}

}  // namespace
}  // namespace grasp::sim
