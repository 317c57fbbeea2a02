#include <gtest/gtest.h>

#include <cmath>

#include "grasp/sim/arm.hpp"
#include "grasp/sim/servo.hpp"

namespace grasp::sim {
namespace {

// An ideal actuator (no lag, dead band, play or quantization) with one property turned on per test.
ActuatorSpec ideal() {
  ActuatorSpec s = ActuatorSpec::hobby_servo("test");
  s.pulse_step_us = 0.0;
  s.tau_s = 0.0;
  s.deadzone = 0.0;
  s.backlash = 0.0;
  s.max_speed = 1e6;
  return s;
}

TEST(Servo, SpeedLimitCapsTravelPerStepAndNeverOvershoots) {
  ActuatorSpec s = ideal();
  s.max_speed = 100.0;  // deg/s
  ServoModel m(s);
  m.command_value(90.0);
  m.step(0.1);
  EXPECT_NEAR(m.output(), 10.0, 1e-9);  // 100 deg/s * 0.1 s
  for (int i = 0; i < 20; ++i) m.step(0.1);
  EXPECT_DOUBLE_EQ(m.output(), 90.0);
}

TEST(Servo, FirstOrderLagApproachesTargetExponentially) {
  ActuatorSpec s = ideal();
  s.tau_s = 0.1;
  ServoModel m(s);
  m.command_value(90.0);
  for (int i = 0; i < 100; ++i) m.step(0.001);  // one time constant
  // Explicit Euler with h = tau/100: 90 * (1 - 0.99^100) = 56.94
  EXPECT_NEAR(m.output(), 90.0 * (1.0 - std::pow(0.99, 100)), 1e-6);
}

TEST(Servo, DeadzoneIgnoresSmallCommandsAndFollowsLargeOnes) {
  ActuatorSpec s = ideal();
  s.deadzone = 1.0;
  ServoModel m(s);
  m.command_value(0.8);
  for (int i = 0; i < 50; ++i) m.step(0.02);
  EXPECT_DOUBLE_EQ(m.output(), 0.0);
  m.command_value(5.0);
  m.step(0.02);
  EXPECT_DOUBLE_EQ(m.output(), 5.0);
}

TEST(Servo, BacklashDelaysOutputOnReversal) {
  ActuatorSpec s = ideal();
  s.backlash = 2.0;  // 1 deg each side
  ServoModel m(s);
  m.command_value(10.0);
  m.step(0.02);
  EXPECT_DOUBLE_EQ(m.motor(), 10.0);
  EXPECT_DOUBLE_EQ(m.output(), 9.0);  // the shaft trails the motor by half the play
  m.command_value(8.0);               // reverse by exactly the play: the shaft does not move
  m.step(0.02);
  EXPECT_DOUBLE_EQ(m.output(), 9.0);
  m.command_value(7.0);  // one more degree: now it follows
  m.step(0.02);
  EXPECT_DOUBLE_EQ(m.output(), 8.0);
}

TEST(Servo, PulsesAreQuantizedToPca9685Steps) {
  ActuatorSpec s = ideal();
  s.pulse_step_us = 20000.0 / 4096.0;  // 4.8828125 us
  ServoModel m(s);
  m.command_pulse_us(1503.0);
  // round(1503 / 4.8828125) = 308 steps = 1503.90625 us -> (1503.90625 - 1500) / (1000/90) deg
  EXPECT_DOUBLE_EQ(m.quantized_pulse_us(), 308 * 4.8828125);
  EXPECT_NEAR(m.target(), (308 * 4.8828125 - 1500.0) * 90.0 / 1000.0, 1e-12);
}

TEST(Servo, PulsesOutsideTheRangeClampToTheMechanicalLimits) {
  ServoModel m(ideal());
  m.command_pulse_us(3000.0);
  EXPECT_DOUBLE_EQ(m.target(), 90.0);
  m.command_pulse_us(100.0);
  EXPECT_DOUBLE_EQ(m.target(), -90.0);
  m.command_pulse_us(std::nan(""));
  EXPECT_DOUBLE_EQ(m.target(), -90.0);  // NaN is ignored, the last command holds
}

TEST(Servo, ValidateNamesTheBadKey) {
  ActuatorSpec s = ideal();
  s.max_speed = 0.0;
  auto st = s.validate();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("max_speed"), std::string::npos);
  s = ideal();
  s.us_per_unit = 0.0;
  EXPECT_FALSE(s.validate().ok());
}

SimArmConfig ideal_arm() {
  SimArmConfig c = default_sim_arm_config();
  for (auto& ch : c.channels) {
    ch.actuator.pulse_step_us = 0.0;
    ch.actuator.deadzone = 0.0;
    ch.actuator.backlash = 0.0;
    ch.actuator.tau_s = 0.0;
  }
  return c;
}

TEST(Wrist, PulsesForMixedAnglesUnmixToPitchAndRoll) {
  auto arm = SimArm::create(ideal_arm());
  ASSERT_TRUE(arm.ok());
  // The firmware mixes m1 = pitch + roll, m2 = pitch - roll: pitch 30, roll 10 -> 40 and 20 deg.
  const double us_per_deg = 1000.0 / 90.0;
  arm->command_pulse_us(arm->channel_of(Role::kWristA), 1500.0 + 40.0 * us_per_deg);
  arm->command_pulse_us(arm->channel_of(Role::kWristB), 1500.0 + 20.0 * us_per_deg);
  for (int i = 0; i < 100; ++i) arm->step(0.02);
  EXPECT_NEAR(arm->servo(arm->channel_of(Role::kWristA)).output(), 40.0, 1e-9);
  EXPECT_NEAR(arm->servo(arm->channel_of(Role::kWristB)).output(), 20.0, 1e-9);
  EXPECT_NEAR(arm->joints().pitch_deg, 30.0, 1e-9);
  EXPECT_NEAR(arm->joints().roll_deg, 10.0, 1e-9);
}

TEST(Wrist, OneServoLaggingShowsUpInBothPitchAndRoll) {
  SimArmConfig cfg = ideal_arm();
  cfg.channels[1].actuator.max_speed = 10.0;  // wrist A is slow
  auto arm = SimArm::create(cfg);
  ASSERT_TRUE(arm.ok());
  JointState q;
  q.pitch_deg = 20.0;  // a = 20, b = 20
  arm->command_joints(q);
  arm->step(0.5);  // A reaches 5 deg, B reaches 20 deg
  EXPECT_NEAR(arm->joints().pitch_deg, 12.5, 1e-9);
  EXPECT_NEAR(arm->joints().roll_deg, -7.5, 1e-9);
}

TEST(Wrist, ConfigRejectsSingularMixAndMissingRoles) {
  SimArmConfig cfg = default_sim_arm_config();
  cfg.wrist_mix << 1, 1, 1, 1;
  auto a = SimArm::create(cfg);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("wrist_mix"), std::string::npos);
  cfg = default_sim_arm_config();
  cfg.channels.pop_back();
  auto b = SimArm::create(cfg);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("claw"), std::string::npos);
}

TEST(Kinematics, EffectorCameraLooksThroughTheJawMidpoint) {
  const ArmGeometry g;
  JointState q;
  q.gantry_x_m = 0.3;
  q.gantry_y_m = 0.0;
  q.gantry_z_m = 0.25;
  q.pitch_deg = 35.0;
  q.yaw_deg = 20.0;
  const Pose claw = claw_pose(g, q);
  const Pose cam = effector_camera_pose(g, q);
  const Eigen::Vector3d d = cam.inverse().apply(claw.t);  // jaw midpoint in camera coordinates
  EXPECT_GT(d.z(), 0.05);
  EXPECT_NEAR(d.x() / d.z(), 0.0, 1e-9);
  EXPECT_NEAR(d.y() / d.z(), 0.0, 1e-3);
}

TEST(Kinematics, PositiveYawTurnsLeftAndPositivePitchTiltsDown) {
  const ArmGeometry g;
  JointState q;
  const Eigen::Vector3d a0 = claw_pose(g, q).R.col(1);
  EXPECT_NEAR(a0.y(), 1.0, 1e-12);  // approach along +y at zero
  q.yaw_deg = 90.0;
  EXPECT_NEAR(claw_pose(g, q).R.col(1).x(), -1.0, 1e-12);  // left = -x
  q.yaw_deg = 0.0;
  q.pitch_deg = 90.0;
  EXPECT_NEAR(claw_pose(g, q).R.col(1).z(), -1.0, 1e-12);  // down
}

TEST(Kinematics, PoseForClawInvertsClawPose) {
  const ArmGeometry g;
  const Eigen::Vector3d p(0.25, 0.18, 0.03);
  const JointState q = pose_for_claw(g, p, -15.0, 55.0, 5.0, 0.0);
  EXPECT_LT((claw_pose(g, q).t - p).norm(), 1e-12);
}

}  // namespace
}  // namespace grasp::sim
