// The camera model the object memory uses: box centre -> table point, and back.
#include <cmath>

#include <gtest/gtest.h>

#include "grasp/control/table_point.hpp"

namespace grasp::control {
namespace {

TEST(TablePoint, CameraLookingStraightDownSeesThePointBelowAtTheImageCentre) {
  CameraMount m{0.0, 0.0, 0.0, 60.0, 45.0};
  ArmView v;
  v.x_m = 0.2;
  v.y_m = 0.3;
  v.z_m = 0.5;
  v.pitch_deg = 90.0;  // tilted straight down
  const auto p = table_point(v, m, 0.5, 0.5, 0.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), 0.2, 1e-12);
  EXPECT_NEAR(p->y(), 0.3, 1e-12);
  // Image right is the claw's right (+x at yaw 0); half the field of view off-axis at 0.5 m
  // is 0.5 * tan(30 degrees) away.
  const auto r = table_point(v, m, 1.0, 0.5, 0.0);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->x(), 0.2 + 0.5 * std::tan(30.0 * 3.14159265358979323846 / 180.0), 1e-9);
}

TEST(TablePoint, YawSignFollowsTheControllersAxisSign) {
  CameraMount m{0.1, 0.0, 0.0, 60.0, 45.0};
  ArmView v;
  v.z_m = 0.4;
  v.pitch_deg = 45.0;
  v.yaw_deg = 30.0;
  v.s_yaw = 1;  // positive yaw turns right (toward +x from +y)
  const auto right = table_point(v, m, 0.5, 0.5, 0.0);
  v.s_yaw = -1;  // positive yaw turns left
  const auto left = table_point(v, m, 0.5, 0.5, 0.0);
  ASSERT_TRUE(right && left);
  EXPECT_GT(right->x(), 0.0);
  EXPECT_LT(left->x(), 0.0);
  EXPECT_NEAR(right->x(), -left->x(), 1e-12);
}

TEST(TablePoint, RoundTripsThroughImagePointAcrossTheImage) {
  CameraMount m;  // the sim's claw camera
  ArmView v;
  v.x_m = 0.3;
  v.y_m = 0.1;
  v.z_m = 0.3;
  v.yaw_deg = -20.0;
  v.pitch_deg = 40.0;
  v.s_yaw = -1;
  for (double cx = 0.05; cx < 1.0; cx += 0.15) {
    for (double cy = 0.05; cy < 1.0; cy += 0.15) {
      const auto p = table_point(v, m, cx, cy, 0.0);
      ASSERT_TRUE(p) << cx << ", " << cy;
      const auto uv = image_point(v, m, Eigen::Vector3d(p->x(), p->y(), 0.0));
      ASSERT_TRUE(uv);
      EXPECT_NEAR(uv->x(), cx, 1e-9);
      EXPECT_NEAR(uv->y(), cy, 1e-9);
    }
  }
}

TEST(TablePoint, TheSamePointSeenFromTwoYawsIsTheSamePoint) {
  // What the angle-only bearing got wrong: a steeply tilted, offset camera.
  CameraMount m;
  ArmView v;
  v.x_m = 0.3;
  v.y_m = 0.1;
  v.z_m = 0.3;
  v.pitch_deg = 45.0;
  v.s_yaw = -1;
  const Eigen::Vector3d object(0.38, 0.32, 0.0);
  for (double yaw : {-25.0, 0.0, 25.0}) {
    v.yaw_deg = yaw;
    const auto uv = image_point(v, m, object);
    ASSERT_TRUE(uv);
    const auto p = table_point(v, m, uv->x(), uv->y(), 0.0);
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->x(), object.x(), 1e-9) << yaw;
    EXPECT_NEAR(p->y(), object.y(), 1e-9) << yaw;
  }
}

TEST(TablePoint, RayThatDoesNotGoDownHasNoTablePoint) {
  CameraMount m{0.0, 0.0, 0.0, 60.0, 45.0};
  ArmView v;
  v.z_m = 0.3;
  v.pitch_deg = -10.0;  // looking up
  EXPECT_FALSE(table_point(v, m, 0.5, 0.5, 0.0));
  v.pitch_deg = 45.0;
  v.z_m = -0.1;  // below the table
  EXPECT_FALSE(table_point(v, m, 0.5, 0.5, 0.0));
  EXPECT_FALSE(table_point(v, m, std::nan(""), 0.5, 0.0));
}

}  // namespace
}  // namespace grasp::control
