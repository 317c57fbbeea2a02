#include "grasp/app/bridge.hpp"

#include <cmath>

#include "grasp/calib/place_slots.hpp"

namespace grasp::app {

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
    const std::vector<Eigen::Vector2d> slots =
        calib::place_slot_points(groups[i].region, calib::kSlotsPerBox, control::kMaxPlaceSlots);
    control::GroupTask& g = task.groups[i];
    g.place_slot_count = 0;
    for (const Eigen::Vector2d& uv : slots) {
      auto p = calib::to_gantry(calib_, uv);
      if (!p) return make_error(p.error().code, "task: groups[" + std::to_string(i) + "] region: " + p.error().message);
      g.place_slots[g.place_slot_count++] = control::GantryTarget{p->x_m, p->y_m, p->z_m};
    }
    g.place_target = g.place_slots[0];
    task.groups[i].max_objects = 0;
    queries.push_back(groups[i].query);
  }
  queries_ = std::move(queries);
  task_id_ = msg.task_id;
  current_ = msg;
  has_task_ = true;
  return task;
}

void TaskBridge::set_queries(std::vector<std::string> queries) {
  queries_ = std::move(queries);
  task_id_ = 0;
  has_task_ = false;
  current_ = proto::TaskMsg{};
}

void TaskBridge::publish(const link::DetectionUpdate& u, ControlIo& io) const {
  if (u.msg.camera == CameraId::kEffector) {
    to_detection_frame(u, io.detections.back());
    io.detections.publish();
  } else if (u.capture_us >= 0) {
    io.similarity.put(SimilarityReading{u.msg.goal_similarity, u.capture_us});
  }
}

void TaskBridge::to_detection_frame(const link::DetectionUpdate& u, control::DetectionFrame& out) const noexcept {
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

}  // namespace grasp::app
