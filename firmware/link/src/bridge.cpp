#include "grasp/link/bridge.hpp"

#include <cmath>

namespace grasp::link {

namespace {
bool set_axis(control::GantryTarget& t, const std::string& axis, double v) {
  if (axis == "gantry_x_m") t.x_m = v;
  else if (axis == "gantry_y_m") t.y_m = v;
  else if (axis == "gantry_z_m") t.z_m = v;
  else return false;
  return true;
}
}  // namespace

Result<control::Task> TaskBridge::set_task(const proto::TaskMsg& msg) {
  const auto& groups = msg.goal.groups;
  if (groups.empty()) return make_error(ErrorCode::kInvalidArgument, "task: the goal has no groups");
  if (groups.size() > control::kMaxGroups) {
    return make_error(ErrorCode::kInvalidArgument, "task: " + std::to_string(groups.size()) + " groups, at most " +
                                                       std::to_string(control::kMaxGroups) + " supported");
  }
  control::Task task;
  task.group_count = static_cast<std::uint32_t>(groups.size());
  std::vector<std::string> queries;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const Bounds& b = groups[i].region.bounds;
    const Eigen::Vector2d centre{(b.x_min + b.x_max) / 2.0, (b.y_min + b.y_max) / 2.0};
    const Eigen::Vector2d p = calib_.shelf_to_gantry.apply(centre);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
      return make_error(ErrorCode::kInvalidArgument,
                        "task: groups[" + std::to_string(i) + "] region centre maps outside the gantry plane");
    }
    control::GantryTarget t;
    if (!set_axis(t, calib_.plane_axes[0], p.x()) || !set_axis(t, calib_.plane_axes[1], p.y()) ||
        !set_axis(t, calib_.fixed_axis, calib_.fixed_m)) {
      return make_error(ErrorCode::kInvalidArgument, "task: calibration names an unknown gantry axis");
    }
    task.groups[i].place_target = t;
    task.groups[i].max_objects = 0;
    queries.push_back(groups[i].query);
  }
  queries_ = std::move(queries);
  task_id_ = msg.task_id;
  current_ = msg;
  has_task_ = true;
  return task;
}

void TaskBridge::to_detection_frame(const DetectionUpdate& u, control::DetectionFrame& out) const noexcept {
  out.clear();
  out.capture_us = u.capture_us;
  for (const Detection& d : u.msg.detections) {
    for (std::size_t g = 0; g < queries_.size(); ++g) {
      if (d.label == queries_[g]) {
        out.push(control::Observation{static_cast<std::uint8_t>(g), d.box, d.logit});
        break;
      }
    }
  }
}

}  // namespace grasp::link
