#pragma once
// Small geometry helpers shared by the world, the arm and the renderer.
//
// World frame W (metres): origin at the front-left corner of the table top, x to the
// right along the 60 cm edge, y away from the front edge (toward the shelf) along the
// 40 cm edge, z up. The table top is the plane z = 0.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace grasp::sim {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double deg_to_rad(double deg) noexcept { return deg * kPi / 180.0; }
inline constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / kPi; }

inline Eigen::Matrix3d rot_x(double a) {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}
inline Eigen::Matrix3d rot_y(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}
inline Eigen::Matrix3d rot_z(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}
// R = Rz(yaw)·Ry(pitch)·Rx(roll), angles in radians (used for part orientations).
inline Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy_rad) {
  return rot_z(rpy_rad.z()) * rot_y(rpy_rad.y()) * rot_x(rpy_rad.x());
}

// A rigid pose: p_parent = R * p_child + t.
struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  [[nodiscard]] Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return R * p + t; }
  [[nodiscard]] Pose inverse() const { return Pose{R.transpose(), -(R.transpose() * t)}; }
  [[nodiscard]] Pose operator*(const Pose& o) const { return Pose{R * o.R, R * o.t + t}; }
};

}  // namespace grasp::sim
