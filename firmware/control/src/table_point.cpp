#include "grasp/control/table_point.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace grasp::control {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct CameraFrame {
  Eigen::Vector3d origin, forward, right, down;  // world frame
};

CameraFrame camera_frame(const ArmView& view, const CameraMount& mount) noexcept {
  // Turning right for yaw * s_yaw > 0 is a clockwise (negative) rotation about +z.
  const double left = -static_cast<double>(view.s_yaw) * view.yaw_deg * kDeg;
  const double down = static_cast<double>(view.s_pitch) * view.pitch_deg * kDeg;
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(left, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-down, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const double t = mount.tilt_deg * kDeg;
  CameraFrame f;
  f.origin = Eigen::Vector3d(view.x_m, view.y_m, view.z_m) + r * Eigen::Vector3d(0.0, mount.forward_m, mount.up_m);
  f.forward = r * Eigen::Vector3d(0.0, std::cos(t), -std::sin(t));
  f.down = r * Eigen::Vector3d(0.0, -std::sin(t), -std::cos(t));
  f.right = r * Eigen::Vector3d(1.0, 0.0, 0.0);
  return f;
}

}  // namespace

std::optional<Eigen::Vector2d> table_point(const ArmView& view, const CameraMount& mount, double cx, double cy,
                                           double table_z_m) noexcept {
  if (!std::isfinite(cx) || !std::isfinite(cy)) return std::nullopt;
  const CameraFrame f = camera_frame(view, mount);
  const double u = (cx - 0.5) * 2.0 * std::tan(mount.hfov_deg * kDeg / 2.0);
  const double v = (cy - 0.5) * 2.0 * std::tan(mount.vfov_deg * kDeg / 2.0);
  const Eigen::Vector3d ray = f.forward + u * f.right + v * f.down;
  const double dz = table_z_m - f.origin.z();
  if (!(ray.z() < -1e-9) || !(dz < 0.0)) return std::nullopt;
  const double lambda = dz / ray.z();
  const Eigen::Vector2d p(f.origin.x() + lambda * ray.x(), f.origin.y() + lambda * ray.y());
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return std::nullopt;
  return p;
}

std::optional<Eigen::Vector2d> image_point(const ArmView& view, const CameraMount& mount,
                                           const Eigen::Vector3d& p) noexcept {
  const CameraFrame f = camera_frame(view, mount);
  const Eigen::Vector3d d = p - f.origin;
  const double z = d.dot(f.forward);
  if (!(z > 1e-9)) return std::nullopt;
  const double u = d.dot(f.right) / z;
  const double v = d.dot(f.down) / z;
  return Eigen::Vector2d(0.5 + u / (2.0 * std::tan(mount.hfov_deg * kDeg / 2.0)),
                         0.5 + v / (2.0 * std::tan(mount.vfov_deg * kDeg / 2.0)));
}

}  // namespace grasp::control
