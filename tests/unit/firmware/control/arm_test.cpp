// Arm model: the differential wrist mixing matrix, pulse clamping, joint and slew limits.
#include <limits>

#include <gtest/gtest.h>

#include "grasp/control/arm.hpp"

namespace grasp::control {
namespace {

constexpr double kEps = 1e-9;

JointVector pose(double yaw, double pitch, double roll, double x, double y, double z, double claw) {
  JointVector q;
  q << yaw, pitch, roll, x, y, z, claw;
  return q;
}

TEST(ArmModel, DifferentialWristMixesPitchPlusAndMinusRoll) {
  const ArmModel arm(default_arm_config());
  const auto a = arm.joints_to_actuators(pose(10.0, 20.0, 5.0, 0.1, 0.2, 0.3, 0.5));
  EXPECT_NEAR(a[0], 10.0, kEps);  // base_yaw
  EXPECT_NEAR(a[1], 25.0, kEps);  // wrist_a: m1 = pitch + roll
  EXPECT_NEAR(a[2], 15.0, kEps);  // wrist_b: m2 = pitch - roll
  EXPECT_NEAR(a[3], 0.1, kEps);   // gantry_x
  EXPECT_NEAR(a[5], 0.3, kEps);   // gantry_z
  EXPECT_NEAR(a[6], 0.5, kEps);   // claw
  EXPECT_EQ(a[7], 0.0);           // unused row
}

TEST(ArmModel, MixingMatrixRowsComeFromConfig) {
  ArmConfig cfg = default_arm_config();
  cfg.actuator_count = 2;
  cfg.actuators[0].mix = {0, 2.0, 0, 0, 0, 0, 0};
  cfg.actuators[1].mix = {0.5, 0, -3.0, 0, 0, 0, 0};
  const ArmModel arm(cfg);
  EXPECT_EQ(arm.mixing()(0, 1), 2.0);
  EXPECT_EQ(arm.mixing()(1, 0), 0.5);
  EXPECT_EQ(arm.mixing()(1, 2), -3.0);
  EXPECT_EQ(arm.mixing().row(2).norm(), 0.0);
  const auto a = arm.joints_to_actuators(pose(4.0, 1.0, 1.0, 0, 0, 0, 0));
  EXPECT_NEAR(a[0], 2.0, kEps);
  EXPECT_NEAR(a[1], -1.0, kEps);
}

TEST(ArmModel, PulsesScaleLinearlyAroundNeutral) {
  const ArmModel arm(default_arm_config());
  const PulseArray p = arm.joints_to_pulses_us(pose(45.0, 9.0, -9.0, 0.3, 0.2, 0.375, 0.25));
  EXPECT_NEAR(p[0], 1500.0 + 45.0 * 2000.0 / 180.0, 1e-6);  // 2000 µs
  EXPECT_NEAR(p[1], 1500.0, 1e-6);                          // pitch + roll = 0
  EXPECT_NEAR(p[2], 1500.0 + 18.0 * 2000.0 / 180.0, 1e-6);  // pitch - roll = 18°
  EXPECT_NEAR(p[3], 1500.0, 1e-6);                          // x = 0.3 m, mid-travel of [0, 0.6]
  EXPECT_NEAR(p[4], 1250.0, 1e-6);                          // y = 0.2 m in [-0.1, 0.7]
  EXPECT_NEAR(p[5], 1500.0, 1e-6);                          // z = 0.375 m, mid-travel of [0, 0.75]
  EXPECT_NEAR(p[6], 1250.0, 1e-6);                          // claw a quarter closed
}

TEST(ArmModel, PulsesClampToEachActuatorRange) {
  ArmConfig cfg = default_arm_config();
  cfg.actuators[1].pulse_min_us = 900.0;
  cfg.actuators[1].pulse_max_us = 2100.0;
  const ArmModel arm(cfg);
  const PulseArray hi = arm.joints_to_pulses_us(pose(1e6, 1e4, 0.0, 9.0, 9.0, 9.0, 9.0));
  const PulseArray lo = arm.joints_to_pulses_us(pose(-1e6, -1e4, 0.0, -9.0, -9.0, -9.0, -9.0));
  for (std::uint32_t i = 0; i < arm.actuator_count(); ++i) {
    const ActuatorConfig& a = cfg.actuators[i];
    EXPECT_EQ(hi[i], a.us_per_unit >= 0 ? a.pulse_max_us : a.pulse_min_us) << a.name;
    EXPECT_EQ(lo[i], a.us_per_unit >= 0 ? a.pulse_min_us : a.pulse_max_us) << a.name;
  }
  EXPECT_EQ(hi[1], 2100.0);
  EXPECT_EQ(lo[1], 900.0);
}

TEST(ArmModel, NonFiniteJointsGiveInRangePulses) {
  const ArmModel arm(default_arm_config());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PulseArray p = arm.joints_to_pulses_us(pose(nan, std::numeric_limits<double>::infinity(), 0, 0, 0, 0, nan));
  for (std::uint32_t i = 0; i < arm.actuator_count(); ++i) {
    EXPECT_GE(p[i], arm.config().actuators[i].pulse_min_us);
    EXPECT_LE(p[i], arm.config().actuators[i].pulse_max_us);
  }
}

TEST(ArmModel, SlewLimitsEveryJointPerTick) {
  const ArmModel arm(default_arm_config());
  const JointVector start = arm.home_pose();
  bool slew = false, limited = false;
  const JointVector next = arm.slew_toward(start, pose(90, -45, 45, 0.6, 0.0, 0.0, 1.0), slew, limited);
  EXPECT_TRUE(slew);
  EXPECT_FALSE(limited);
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const double step = std::abs(next[static_cast<int>(j)] - start[static_cast<int>(j)]);
    EXPECT_NEAR(step, arm.config().joints[j].slew_per_tick, 1e-12) << joint_name(static_cast<Joint>(j));
  }
}

TEST(ArmModel, SlewReachesNearbyTargetExactly) {
  const ArmModel arm(default_arm_config());
  const JointVector start = arm.home_pose();
  JointVector target = start;
  target[idx(Joint::kYaw)] += 1.0;  // under the 3°/tick limit
  EXPECT_EQ(arm.slew_toward(start, target)[idx(Joint::kYaw)], target[idx(Joint::kYaw)]);
}

TEST(ArmModel, TargetsBeyondLimitsAreClampedAndFlagged) {
  ArmConfig cfg = default_arm_config();
  cfg.joints[idx(Joint::kYaw)].slew_per_tick = 1000.0;
  const ArmModel arm(cfg);
  bool slew = false, limited = false;
  const JointVector next = arm.slew_toward(arm.home_pose(), pose(500.0, 0, 0, 0.3, 0.2, 0.25, 0), slew, limited);
  EXPECT_TRUE(limited);
  EXPECT_EQ(next[idx(Joint::kYaw)], 90.0);
}

TEST(ArmModel, NonFiniteTargetHoldsPreviousValue) {
  const ArmModel arm(default_arm_config());
  JointVector prev = arm.home_pose();
  prev[idx(Joint::kYaw)] = 12.0;
  JointVector target = prev;
  target[idx(Joint::kYaw)] = std::numeric_limits<double>::quiet_NaN();
  bool slew = false, limited = false;
  EXPECT_EQ(arm.slew_toward(prev, target, slew, limited)[idx(Joint::kYaw)], 12.0);
  EXPECT_TRUE(limited);
}

TEST(ArmModel, HomeAndSafePosesComeFromConfig) {
  const ArmConfig cfg = default_arm_config();
  const ArmModel arm(cfg);
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(arm.home_pose()[static_cast<int>(j)], cfg.joints[j].home);
    EXPECT_EQ(arm.safe_pose()[static_cast<int>(j)], cfg.joints[j].safe);
  }
}

TEST(Joint, NamesRoundTrip) {
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    Joint out{};
    ASSERT_TRUE(parse_joint_name(joint_name(static_cast<Joint>(j)), out));
    EXPECT_EQ(out, static_cast<Joint>(j));
  }
  Joint out{};
  EXPECT_FALSE(parse_joint_name("elbow_deg", out));
}

}  // namespace
}  // namespace grasp::control
