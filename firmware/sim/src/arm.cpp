#include "grasp/sim/arm.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace grasp::sim {

double ArmGeometry::opening_m(double claw) const noexcept { return max_opening_m * (1.0 - std::clamp(claw, 0.0, 1.0)); }

namespace {

Eigen::Matrix3d claw_rotation(const JointState& q) {
  return rot_z(deg_to_rad(q.yaw_deg)) * rot_x(-deg_to_rad(q.pitch_deg)) * rot_y(deg_to_rad(q.roll_deg));
}

const char* role_name(Role r) {
  switch (r) {
    case Role::kYaw:
      return "yaw";
    case Role::kWristA:
      return "wrist_a";
    case Role::kWristB:
      return "wrist_b";
    case Role::kGantryX:
      return "gantry_x";
    case Role::kGantryY:
      return "gantry_y";
    case Role::kGantryZ:
      return "gantry_z";
    case Role::kClaw:
      return "claw";
  }
  return "?";
}

}  // namespace

Pose claw_pose(const ArmGeometry& g, const JointState& q) {
  Pose p;
  p.R = claw_rotation(q);
  const Eigen::Vector3d pivot(q.gantry_x_m, q.gantry_y_m, q.gantry_z_m);
  p.t = pivot + p.R * Eigen::Vector3d(0.0, g.wrist_to_jaw_m, 0.0);
  return p;
}

Pose effector_camera_pose(const ArmGeometry& g, const JointState& q) {
  return effector_camera_pose(g, claw_pose(g, q));
}

Pose effector_camera_pose(const ArmGeometry& g, const Pose& claw) {
  const double th = deg_to_rad(g.camera_tilt_deg);
  const double c = std::cos(th), s = std::sin(th);
  Eigen::Matrix3d cam_in_claw;  // columns: camera x, y, z in claw coordinates
  cam_in_claw.col(0) = Eigen::Vector3d(1, 0, 0);
  cam_in_claw.col(1) = Eigen::Vector3d(0, -s, -c);
  cam_in_claw.col(2) = Eigen::Vector3d(0, c, -s);
  return claw * Pose{cam_in_claw, g.camera_offset_m};
}

JointState pose_for_claw(const ArmGeometry& g, const Eigen::Vector3d& jaw_midpoint_m, double yaw_deg, double pitch_deg,
                         double roll_deg, double claw) {
  JointState q;
  q.yaw_deg = yaw_deg;
  q.pitch_deg = pitch_deg;
  q.roll_deg = roll_deg;
  q.claw = claw;
  const Eigen::Vector3d pivot = jaw_midpoint_m - claw_rotation(q) * Eigen::Vector3d(0.0, g.wrist_to_jaw_m, 0.0);
  q.gantry_x_m = pivot.x();
  q.gantry_y_m = pivot.y();
  q.gantry_z_m = pivot.z();
  return q;
}

Status SimArmConfig::validate() const {
  std::array<int, 7> seen{};
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const auto r = static_cast<std::size_t>(channels[i].role);
    if (r >= seen.size())
      return make_error(ErrorCode::kInvalidArgument, "channels[" + std::to_string(i) + "].role: unknown role");
    ++seen[r];
    if (auto s = channels[i].actuator.validate(); !s)
      return make_error(ErrorCode::kInvalidArgument, "channels[" + std::to_string(i) + "]: " + s.error().message);
  }
  for (std::size_t r = 0; r < seen.size(); ++r) {
    if (seen[r] != 1)
      return make_error(ErrorCode::kInvalidArgument, std::string("channels: role '") + role_name(static_cast<Role>(r)) +
                                                         "' must appear exactly once, appears " +
                                                         std::to_string(seen[r]) + " times");
  }
  if (std::abs(wrist_mix.determinant()) < 1e-9)
    return make_error(ErrorCode::kInvalidArgument, "wrist_mix: must be invertible (|det| >= 1e-9)");
  if (!(geometry.max_opening_m > geometry.min_grip_m) || !(geometry.min_grip_m >= 0.0))
    return make_error(ErrorCode::kInvalidArgument, "geometry.max_opening_m: must exceed min_grip_m >= 0");
  if (!(geometry.camera_hfov_deg > 1.0 && geometry.camera_hfov_deg < 170.0))
    return make_error(ErrorCode::kInvalidArgument, "geometry.camera_hfov_deg: must be in (1, 170)");
  return {};
}

SimArmConfig default_sim_arm_config() {
  SimArmConfig c;
  auto yaw = ActuatorSpec::hobby_servo("yaw");
  auto wa = ActuatorSpec::hobby_servo("wrist_a");
  auto wb = ActuatorSpec::hobby_servo("wrist_b");
  c.channels = {
      {Role::kYaw, yaw},
      {Role::kWristA, wa},
      {Role::kWristB, wb},
      {Role::kGantryX, ActuatorSpec::gantry_axis("gantry_x", 0.0, 0.60, 0.15)},
      {Role::kGantryY, ActuatorSpec::gantry_axis("gantry_y", -0.10, 0.70, 0.15)},
      {Role::kGantryZ, ActuatorSpec::gantry_axis("gantry_z", 0.0, 0.75, 0.15)},
      {Role::kClaw, ActuatorSpec::claw_servo("claw")},
  };
  return c;
}

Result<SimArm> SimArm::create(const SimArmConfig& cfg) {
  if (auto s = cfg.validate(); !s) return s.error();
  SimArm arm;
  arm.cfg_ = cfg;
  arm.unmix_ = cfg.wrist_mix.inverse();
  arm.servos_.reserve(cfg.channels.size());
  for (std::size_t i = 0; i < cfg.channels.size(); ++i) {
    arm.servos_.emplace_back(cfg.channels[i].actuator);
    arm.role_channel_[static_cast<std::size_t>(cfg.channels[i].role)] = i;
  }
  return arm;
}

void SimArm::command_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept {
  const std::size_t n = std::min(pulses_us.size(), servos_.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (pulses_us[i] != 0) servos_[i].command_pulse_us(pulses_us[i]);
  }
}

void SimArm::command_pulse_us(std::size_t channel, double pulse_us) noexcept {
  if (channel < servos_.size()) servos_[channel].command_pulse_us(pulse_us);
}

Eigen::Vector2d SimArm::mix_wrist(double pitch_deg, double roll_deg) const noexcept {
  return cfg_.wrist_mix * Eigen::Vector2d(pitch_deg, roll_deg);
}

Eigen::Vector2d SimArm::unmix_wrist(double a_deg, double b_deg) const noexcept {
  return unmix_ * Eigen::Vector2d(a_deg, b_deg);
}

void SimArm::command_joints(const JointState& q) noexcept {
  const Eigen::Vector2d ab = mix_wrist(q.pitch_deg, q.roll_deg);
  servos_[channel_of(Role::kYaw)].command_value(q.yaw_deg);
  servos_[channel_of(Role::kWristA)].command_value(ab.x());
  servos_[channel_of(Role::kWristB)].command_value(ab.y());
  servos_[channel_of(Role::kGantryX)].command_value(q.gantry_x_m);
  servos_[channel_of(Role::kGantryY)].command_value(q.gantry_y_m);
  servos_[channel_of(Role::kGantryZ)].command_value(q.gantry_z_m);
  servos_[channel_of(Role::kClaw)].command_value(q.claw);
}

void SimArm::reset(const JointState& q) noexcept {
  const Eigen::Vector2d ab = mix_wrist(q.pitch_deg, q.roll_deg);
  servos_[channel_of(Role::kYaw)].reset(q.yaw_deg);
  servos_[channel_of(Role::kWristA)].reset(ab.x());
  servos_[channel_of(Role::kWristB)].reset(ab.y());
  servos_[channel_of(Role::kGantryX)].reset(q.gantry_x_m);
  servos_[channel_of(Role::kGantryY)].reset(q.gantry_y_m);
  servos_[channel_of(Role::kGantryZ)].reset(q.gantry_z_m);
  servos_[channel_of(Role::kClaw)].reset(q.claw);
}

void SimArm::step(double dt_s) noexcept {
  for (ServoModel& s : servos_) s.step(dt_s);
}

JointState SimArm::joints() const noexcept {
  JointState q;
  q.yaw_deg = servos_[channel_of(Role::kYaw)].output();
  const Eigen::Vector2d pr =
      unmix_wrist(servos_[channel_of(Role::kWristA)].output(), servos_[channel_of(Role::kWristB)].output());
  q.pitch_deg = pr.x();
  q.roll_deg = pr.y();
  q.gantry_x_m = servos_[channel_of(Role::kGantryX)].output();
  q.gantry_y_m = servos_[channel_of(Role::kGantryY)].output();
  q.gantry_z_m = servos_[channel_of(Role::kGantryZ)].output();
  q.claw = servos_[channel_of(Role::kClaw)].output();
  return q;
}

}  // namespace grasp::sim
