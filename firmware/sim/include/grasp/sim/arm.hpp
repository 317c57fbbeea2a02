#pragma once
// The simulated arm: a gantry carrying a yaw joint, a differential wrist (pitch and roll)
// and a claw, driven by servo pulses exactly as the real wiring is.
//
// Joint units follow control::Joint: yaw/pitch/roll in degrees, gantry axes in metres,
// claw normalized [0,1] (0 = fully open, 1 = fully closed).
//
// Frames (see geometry.hpp for the world frame):
// - The gantry carriage puts the wrist pivot at (gantry_x_m, gantry_y_m, gantry_z_m).
// - Claw frame C: x = jaw closing axis (lateral), y = approach axis, z = claw "up".
//   R_WC = Rz(yaw)·Rx(-pitch)·Ry(roll). At yaw = pitch = roll = 0 the claw points along +y
//   (toward the shelf), horizontal. Positive pitch tilts the approach axis DOWN; positive
//   yaw turns it to the LEFT (counter-clockwise seen from above); roll turns about the
//   approach axis. The claw origin is the midpoint between the jaws, wrist_to_jaw_m ahead
//   of the pivot.
// - Effector camera: OpenCV axes (x right = +x_C, y down ~ -z_C, z forward ~ +y_C), at
//   camera_offset_m in the claw frame, looking along the approach axis tilted down by
//   camera_tilt_deg toward the jaws.
//   So a target right of the image centre needs NEGATIVE yaw (s_yaw = -1), and a target
//   below the centre needs MORE pitch (s_pitch = +1).
//
// Wiring: each output channel drives one physical actuator (a Role). The wrist servos A
// and B see the mixed angles [a; b] = M·[pitch; roll] (default M = [[1, 1], [1, -1]]:
// a = pitch + roll, b = pitch - roll); the sim inverts M on the servos' OUTPUT angles, so
// servo lag, dead band and backlash show up in pitch and roll the way they do on the arm.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "grasp/proto/result.hpp"
#include "grasp/sim/geometry.hpp"
#include "grasp/sim/servo.hpp"

namespace grasp::sim {

struct JointState {
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  double gantry_x_m = 0.0;
  double gantry_y_m = 0.0;
  double gantry_z_m = 0.0;
  double claw = 0.0;  // 0 open .. 1 closed
};

struct ArmGeometry {
  double wrist_to_jaw_m = 0.16;        // pivot -> jaw midpoint, along the approach axis
  double jaw_length_m = 0.05;          // along the approach axis
  double jaw_thickness_m = 0.016;      // along claw z
  double max_opening_m = 0.09;         // gap between the jaws when fully open (claw = 0)
  double min_grip_m = 0.004;           // thinner objects slip through the closed jaws
  double lateral_tolerance_m = 0.006;  // jaws centre an object this far outside the open gap
  // Camera in the claw frame: 7 cm behind the jaw midpoint and 2 cm above it, tilted down
  // so its optical axis passes through the jaw midpoint -- a box centred in the image is
  // then between the jaws when it is close, which is what the paper's controller assumes.
  Eigen::Vector3d camera_offset_m{0.0, -0.07, 0.02};
  double camera_tilt_deg = 15.95;  // atan(0.02 / 0.07): down, about claw x
  double camera_hfov_deg = 62.2;   // PiCam v2

  [[nodiscard]] double opening_m(double claw) const noexcept;
};

// Pose of the claw frame C in the world (origin at the jaw midpoint).
Pose claw_pose(const ArmGeometry& g, const JointState& q);
// Pose of the effector camera (OpenCV axes) in the world.
Pose effector_camera_pose(const ArmGeometry& g, const JointState& q);
// The same from the claw frame's pose (an engine whose claw body lags the joints).
Pose effector_camera_pose(const ArmGeometry& g, const Pose& claw);
// Inverse of claw_pose for the gantry: the joint state that puts the jaw midpoint at
// `jaw_midpoint_m` with the given wrist angles (scripted grasps, tests, calibration).
JointState pose_for_claw(const ArmGeometry& g, const Eigen::Vector3d& jaw_midpoint_m, double yaw_deg, double pitch_deg,
                         double roll_deg, double claw);

enum class Role : std::uint8_t { kYaw, kWristA, kWristB, kGantryX, kGantryY, kGantryZ, kClaw };

struct ChannelSpec {
  Role role = Role::kYaw;
  ActuatorSpec actuator;
};

struct SimArmConfig {
  std::vector<ChannelSpec> channels;  // index = servo output channel
  Eigen::Matrix2d wrist_mix = (Eigen::Matrix2d() << 1, 1, 1, -1).finished();
  ArmGeometry geometry;

  // Every Role exactly once, each actuator valid, wrist_mix invertible.
  [[nodiscard]] Status validate() const;
};

// Channels in control::Joint order: 0 yaw, 1 wrist A, 2 wrist B, 3 gantry x, 4 gantry y,
// 5 gantry z, 6 claw. Gantry ranges: x [0, 0.60] m, y [-0.10, 0.70] m, z [0, 0.75] m, 0.15 m/s.
SimArmConfig default_sim_arm_config();

class SimArm {
 public:
  static Result<SimArm> create(const SimArmConfig& cfg);

  [[nodiscard]] std::size_t channel_count() const noexcept { return servos_.size(); }
  // One pulse per channel (µs). Values of 0 mean "no pulse": the servo holds where it is
  // (a limp hobby servo under no load does not fall in this model). Extra entries are ignored.
  void command_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept;
  void command_pulse_us(std::size_t channel, double pulse_us) noexcept;
  // Command joint targets directly (mixed through M like the firmware does), bypassing pulses.
  void command_joints(const JointState& q) noexcept;
  // Put every actuator at the pose with no motion (scenario start).
  void reset(const JointState& q) noexcept;
  void step(double dt_s) noexcept;

  // Joint state from the actuators' output shafts (wrist un-mixed).
  [[nodiscard]] JointState joints() const noexcept;
  [[nodiscard]] const ServoModel& servo(std::size_t channel) const noexcept { return servos_[channel]; }
  [[nodiscard]] const SimArmConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] std::size_t channel_of(Role role) const noexcept {
    return role_channel_[static_cast<std::size_t>(role)];
  }

  // The wrist's physical servo angles [a; b] for (pitch, roll), and back.
  [[nodiscard]] Eigen::Vector2d mix_wrist(double pitch_deg, double roll_deg) const noexcept;
  [[nodiscard]] Eigen::Vector2d unmix_wrist(double a_deg, double b_deg) const noexcept;

 private:
  SimArmConfig cfg_;
  Eigen::Matrix2d unmix_;
  std::vector<ServoModel> servos_;
  std::array<std::size_t, 7> role_channel_{};
};

}  // namespace grasp::sim
