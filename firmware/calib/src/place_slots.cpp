#include "grasp/calib/place_slots.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace grasp::calib {

std::vector<Eigen::Vector2d> place_slot_points(const Region& region, std::size_t per_box, std::size_t max_slots) {
  std::vector<Box> boxes = region.boxes;
  if (boxes.empty()) {
    const Bounds& b = region.bounds;
    boxes.push_back(Box{(b.x_min + b.x_max) / 2.0, (b.y_min + b.y_max) / 2.0, b.x_max - b.x_min, b.y_max - b.y_min});
  }
  per_box = std::max<std::size_t>(per_box, 1);
  // Across-the-box positions in centre-out order: fractions (k + 1) / (per_box + 1).
  std::vector<std::size_t> order(per_box);
  for (std::size_t k = 0; k < per_box; ++k) order[k] = k;
  const double mid = (static_cast<double>(per_box) - 1.0) / 2.0;
  std::stable_sort(order.begin(), order.end(), [mid](std::size_t a, std::size_t b) {
    return std::fabs(static_cast<double>(a) - mid) < std::fabs(static_cast<double>(b) - mid);
  });
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k : order) {
    const double f = static_cast<double>(k + 1) / static_cast<double>(per_box + 1);
    for (const Box& b : boxes) {
      if (out.size() >= max_slots) return out;
      out.emplace_back(b.cx - b.w / 2.0 + f * b.w, b.cy);
    }
  }
  return out;
}

namespace {
bool set_axis(GantryPoint& p, const std::string& axis, double v) {
  if (axis == "gantry_x_m")
    p.x_m = v;
  else if (axis == "gantry_y_m")
    p.y_m = v;
  else if (axis == "gantry_z_m")
    p.z_m = v;
  else
    return false;
  return true;
}
}  // namespace

Result<GantryPoint> to_gantry(const ShelfCalibration& calibration, const Eigen::Vector2d& uv) {
  const Eigen::Vector2d p = calibration.shelf_to_gantry.apply(uv);
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
    return make_error(ErrorCode::kInvalidArgument, "shelf point (" + std::to_string(uv.x()) + ", " +
                                                       std::to_string(uv.y()) + ") maps outside the gantry plane");
  }
  GantryPoint g;
  if (!set_axis(g, calibration.plane_axes[0], p.x()) || !set_axis(g, calibration.plane_axes[1], p.y()) ||
      !set_axis(g, calibration.fixed_axis, calibration.fixed_m)) {
    return make_error(ErrorCode::kInvalidArgument, "calibration names an unknown gantry axis");
  }
  return g;
}

}  // namespace grasp::calib
