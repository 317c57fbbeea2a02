#pragma once
// Where an effector-camera box lies on the table: the ray through the box centre, from the
// camera on the claw, intersected with the table plane. The object memory identifies objects by
// this point (an angle-only "bearing" mixes up objects: with the camera tilted 55 degrees down, a
// box at the image edge is ~1.7x further round in yaw than its image offset times the field of
// view says, and the camera sits ~9 cm from the yaw axis, so views from two yaws disagree).
//
// Geometry (the arm's, as in firmware/sim): the gantry puts the wrist pivot at (x, y, z); yaw
// turns about the vertical through the pivot, pitch tilts the claw down. Claw frame: x = image
// right, y = forward, z = up. The camera sits `forward_m` ahead of and `up_m` above the pivot in
// that frame, its optical axis tilted `tilt_deg` below the claw's forward axis. The controller's
// axis signs say which way is which: a box right of centre needs a yaw of sign s_yaw, so the
// camera turns right for yaw * s_yaw > 0; it tilts down for pitch * s_pitch > 0.
//
// Pure and RT-safe (no allocation).

#include <optional>

#include <Eigen/Core>

namespace grasp::control {

struct CameraMount {
  double forward_m = 0.09;  // PiCam on the sim's claw: 7 cm behind the jaw midpoint (16 cm ahead)
  double up_m = 0.02;
  double tilt_deg = 15.95;
  double hfov_deg = 62.2;
  double vfov_deg = 48.8;
};

struct ArmView {
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;  // wrist pivot (gantry)
  double yaw_deg = 0.0, pitch_deg = 0.0;
  int s_yaw = 1, s_pitch = 1;
};

// The table-plane point (x, y) seen at normalized image point (cx, cy), or nullopt when that ray
// does not go down to the plane z = table_z_m (camera level or looking up, or below the plane).
std::optional<Eigen::Vector2d> table_point(const ArmView& view, const CameraMount& mount, double cx, double cy,
                                           double table_z_m) noexcept;

// The inverse: where the camera sees world point `p` (normalized image coordinates, which may be
// outside [0, 1]), or nullopt when it is behind the camera.
std::optional<Eigen::Vector2d> image_point(const ArmView& view, const CameraMount& mount,
                                           const Eigen::Vector3d& p) noexcept;

}  // namespace grasp::control
