#include "grasp/sim/physics.hpp"

#include <cmath>
#include <string>

namespace grasp::sim {

namespace {
constexpr std::size_t kMaxEvents = 4096;
}  // namespace

std::string_view to_string(Physics p) noexcept { return p == Physics::kMujoco ? "mujoco" : "kinematic"; }

Result<Physics> parse_physics(std::string_view name) {
  if (name == "kinematic") return Physics::kKinematic;
  if (name == "mujoco") return Physics::kMujoco;
  return make_error(ErrorCode::kInvalidArgument,
                    "physics: '" + std::string(name) + "' is not one of kinematic, mujoco");
}

bool mujoco_available() noexcept {
#ifdef GRASP_HAVE_MUJOCO
  return true;
#else
  return false;
#endif
}

Status MujocoParams::validate() const {
  if (!(timestep_s >= 1e-4 && timestep_s <= 0.005))
    return make_error(ErrorCode::kInvalidArgument, "timestep_s: must be in [0.0001, 0.005]");
  if (!(grip_force_n > 0.5 && grip_force_n <= 100.0))
    return make_error(ErrorCode::kInvalidArgument, "grip_force_n: must be in (0.5, 100]");
  if (!(impratio >= 1.0 && impratio <= 100.0))
    return make_error(ErrorCode::kInvalidArgument, "impratio: must be in [1, 100]");
  if (!(settle_s >= 0.0 && settle_s <= 5.0))
    return make_error(ErrorCode::kInvalidArgument, "settle_s: must be in [0, 5]");
  if (!(release_after_s >= 0.0 && release_after_s <= 1.0))
    return make_error(ErrorCode::kInvalidArgument, "release_after_s: must be in [0, 1]");
  return {};
}

std::string_view to_string(Support s) noexcept {
  switch (s) {
    case Support::kTable:
      return "table";
    case Support::kShelf:
      return "shelf";
    case Support::kHeld:
      return "held";
    case Support::kFloor:
      return "floor";
  }
  return "?";
}

Status ShelfGeometry::validate() const {
  if (count < 1 || count > 8) return make_error(ErrorCode::kInvalidArgument, "shelf.count: must be in [1, 8]");
  if (!(x_max_m > x_min_m + 0.1))
    return make_error(ErrorCode::kInvalidArgument, "shelf.x_min_m/x_max_m: need at least 0.1 m width");
  if (!(y_back_m > y_front_m + 0.05))
    return make_error(ErrorCode::kInvalidArgument, "shelf.y_front_m/y_back_m: need at least 0.05 m depth");
  if (!(spacing_m > board_thickness_m + 0.03))
    return make_error(ErrorCode::kInvalidArgument, "shelf.spacing_m: must exceed board_thickness_m + 0.03 m");
  if (!(board_thickness_m > 0.0))
    return make_error(ErrorCode::kInvalidArgument, "shelf.board_thickness_m: must be > 0");
  return {};
}

std::optional<int> ShelfGeometry::compartment_at(const Eigen::Vector3d& p) const noexcept {
  if (p.x() < x_min_m || p.x() > x_max_m || p.y() < y_front_m - 0.02 || p.y() > y_back_m) return std::nullopt;
  for (int k = 0; k < count; ++k) {
    const double lo = board_top_z(k);
    const double hi = k == 0 ? roof_z() : board_top_z(k - 1) - board_thickness_m;
    if (p.z() >= lo && p.z() < hi) return k;
  }
  return std::nullopt;
}

void SceneState::push_event(const GraspEvent& e) {
  if (events.size() >= kMaxEvents) events.erase(events.begin());
  events.push_back(e);
}

}  // namespace grasp::sim
