#pragma once
// Link messages -> the control FSM's inputs (pure; start-up/link-thread code, it allocates only
// in set_task).
//
//   TaskMsg (a GoalState)  -> control::Task: one GroupTask per goal group, its place slots
//                             spread over the group's region boxes (calib::place_slot_points)
//                             and mapped from shelf-image coordinates to the gantry through the
//                             shelf calibration; place_target is the first slot.
//   DetectionsMsg          -> control::DetectionFrame: each detection's label is matched to the
//                             task's group queries (the detector only returns query labels), so
//                             Observation::group is that group's index; labels of no group are
//                             dropped. capture_us is the capture time the link stamped (-1 if
//                             unknown, which the FSM treats as stale: never move on it).
//   a reply -> ControlIo       publish(): what the link thread does with every reply (effector
//                             detections into the detections mailbox, the shelf view's S into
//                             the similarity mailbox); the experiments deliver their emulated
//                             replies through the same call.

#include <cstdint>
#include <string>
#include <vector>

#include "grasp/app/control_tick.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/link/client.hpp"
#include "grasp/proto/messages.hpp"

namespace grasp::app {

class TaskBridge {
 public:
  explicit TaskBridge(calib::ShelfCalibration calibration) : calib_(std::move(calibration)) {}

  // Builds the control task for `msg` and remembers its group queries. Errors: no groups, too
  // many groups, or a region point that maps outside the plane (NaN).
  Result<control::Task> set_task(const proto::TaskMsg& msg);

  // Only the group queries, for a task built without a goal region (the experiments' single-target
  // grasp-and-lift trial, which never places): detections map to these groups. is_current() is
  // false afterwards.
  void set_queries(std::vector<std::string> queries);

  // RT-safe apart from string comparisons (no allocation).
  void to_detection_frame(const link::DetectionUpdate& update, control::DetectionFrame& out) const noexcept;

  // Hands one reply to the loop's mailboxes: effector detections (to_detection_frame) into
  // io.detections; the shelf camera's goal similarity into io.similarity, stamped with its capture
  // time, unless that time is unknown (< 0). Link-thread side of ControlIo (one writer per box).
  void publish(const link::DetectionUpdate& update, ControlIo& io) const;

  [[nodiscard]] const std::vector<std::string>& queries() const noexcept { return queries_; }
  [[nodiscard]] std::uint32_t task_id() const noexcept { return task_id_; }
  // True when `msg` is the task already running (same id and goal): a host that restarted and
  // re-sends it must not restart the arm's task.
  [[nodiscard]] bool is_current(const proto::TaskMsg& msg) const noexcept { return has_task_ && msg == current_; }

 private:
  calib::ShelfCalibration calib_;
  std::vector<std::string> queries_;
  std::uint32_t task_id_ = 0;
  bool has_task_ = false;
  proto::TaskMsg current_;
};

}  // namespace grasp::app
