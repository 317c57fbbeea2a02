// The task FSM's carrying states: GRASP (close the claw), LIFT (raise, and look whether the object
// came along), PLACE (travel to the group's place target, then down) and RELEASE (open, raise,
// then the next object or DONE). See task_controller.hpp for the transitions.
#include <algorithm>
#include <cmath>

#include "grasp/control/task_controller.hpp"
#include "task_constants.hpp"

namespace grasp::control {

using task_detail::kClawClosed;
using task_detail::kClawOpen;

void TaskController::begin_grasp(const Selection& sel, std::int64_t now_us) noexcept {
  active_group_ = sel.target.group;
  grasp_box_ = sel.target.box;
  enter(TaskState::kGrasp, now_us);
}

void TaskController::on_grasp(const TickInput& in, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;
  target_[idx(Joint::kClaw)] = kClawClosed;
  target_ = arm_.clamp_to_limits(target_, commanded_);
  if (in.gripper == GripperState::kClosedEmpty) {
    grasp_missed(now, out);
  } else if (in.gripper == GripperState::kHolding ||
             // Without gripper feedback: the claw is commanded shut and has had grasp_ms.
             (now - state_entered_us_ >= fsm_.grasp_us && reached(target_, {Joint::kClaw}))) {
    carrying_ = true;
    enter(TaskState::kLift, now);
  }
}

void TaskController::on_lift(const TickInput& in, bool new_frame, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;
  target_[idx(fsm_.approach_axis)] = fsm_.lift_to;
  target_ = arm_.clamp_to_limits(target_, commanded_);
  if (phase_ == 0) {
    if (!settled(reached(target_, {fsm_.approach_axis}), fsm_.settle_us, now)) return;
    // With a task switch pending, the detections answer the new task's queries: they cannot tell
    // whether this object is held, and a wrong "missed" would open the claw up here.
    if (fsm_.verify_frames <= 0 || in.gripper != GripperState::kUnknown || switch_pending_) {
      enter(TaskState::kPlace, now);
      return;
    }
    phase_ = 1;  // look before carrying: only frames captured from up here count
    phase_started_us_ = -1;
    verify_after_us_ = now;
    verify_seen_ = 0;
    verify_group_seen_ = false;
    return;
  }
  if (!new_frame || in.detections.capture_us < verify_after_us_) return;
  verify_grasp(in, out);
}

void TaskController::verify_grasp(const TickInput& in, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;
  ++verify_seen_;
  const std::uint32_t n = std::min<std::uint32_t>(in.detections.count, kMaxObservations);
  const double grasp_area = area_fraction(grasp_box_);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Observation& o = in.detections.items[i];
    if (!is_valid_observation(o) || static_cast<int>(o.group) != active_group_) continue;
    verify_group_seen_ = true;
    const double dx = o.box.cx - grasp_box_.cx;
    const double dy = o.box.cy - grasp_box_.cy;
    if (std::sqrt(dx * dx + dy * dy) <= fsm_.verify_radius &&
        area_fraction(o.box) >= fsm_.verify_area_ratio * grasp_area) {
      out.flags |= kFlagGraspVerified;
      enter(TaskState::kPlace, now);
      return;
    }
  }
  if (verify_seen_ < fsm_.verify_frames) return;
  if (verify_group_seen_) {
    grasp_missed(now, out);  // the target is still in view, but not in the claw
  } else {
    // Nothing seen at all: cannot tell. In the sim runs this was a held object about as
    // often as a missed one, and opening the claw on a held one costs the object.
    enter(TaskState::kPlace, now);
  }
}

void TaskController::on_place(std::int64_t now_us) noexcept {
  const GantryTarget& pt = place_target_for(active_group_);
  if (phase_ == 0) {
    // Travel at lift height first so the carried object clears the table.
    target_[idx(Joint::kGantryX)] = pt.x_m;
    target_[idx(Joint::kGantryY)] = pt.y_m;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    if (settled(reached(target_, {Joint::kGantryX, Joint::kGantryY}), fsm_.settle_us, now_us)) {
      phase_ = 1;
      phase_started_us_ = -1;
    }
    return;
  }
  target_[idx(Joint::kGantryZ)] = pt.z_m;
  target_ = arm_.clamp_to_limits(target_, commanded_);
  if (settled(reached(target_, {Joint::kGantryZ}), fsm_.settle_us, now_us)) enter(TaskState::kRelease, now_us);
}

void TaskController::on_release(std::int64_t now_us, TickOutput& out) noexcept {
  if (phase_ == 0) {
    target_[idx(Joint::kClaw)] = kClawOpen;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    if (settled(reached(target_, {Joint::kClaw}), fsm_.release_us, now_us)) {
      phase_ = 1;
      phase_started_us_ = -1;
    }
    return;
  }
  target_[idx(fsm_.approach_axis)] = fsm_.lift_to;
  target_ = arm_.clamp_to_limits(target_, commanded_);
  if (settled(reached(target_, {fsm_.approach_axis}), fsm_.settle_us, now_us)) finish_release(now_us, out);
}

void TaskController::finish_release(std::int64_t now_us, TickOutput& out) noexcept {
  if (carrying_ && active_group_ >= 0) {
    // Something was delivered from this station: it was not empty, look there again.
    grasp_retries_ = 0;
    search_.delivered(now_us);
    const auto g = static_cast<std::size_t>(active_group_);
    memory_.delivered();
    ++placed_[g];
    ++placed_total_;
    const std::uint16_t max = task_.groups[g].max_objects;
    if (max > 0 && placed_[g] >= max) resolved_ |= GroupMask{1} << g;
  }
  carrying_ = false;
  active_group_ = -1;
  missed_frames_ = 0;
  const bool advance = station_advance_pending_;
  station_advance_pending_ = false;
  if (switch_pending_) {
    out.flags |= kFlagTaskSwitched;
    begin_task(pending_task_, now_us);  // the claw is open and raised: the new task may begin
  } else if (!any_unresolved()) {
    enter_done(now_us);
  } else if (advance) {
    station_exhausted(now_us, out);
  } else {
    enter_search(now_us);
  }
}

void TaskController::grasp_missed(std::int64_t now_us, TickOutput& out) noexcept {
  out.flags |= kFlagGraspMissed;
  carrying_ = false;
  // Retry here a bounded number of times; after that the station is given up once the claw
  // is open again (an object that cannot be picked from here may be from another station).
  if (++grasp_retries_ > fsm_.max_grasp_retries) station_advance_pending_ = true;
  enter(TaskState::kRelease, now_us);
}

const GantryTarget& TaskController::place_target_for(int group) const noexcept {
  const GroupTask& g = task_.groups[static_cast<std::size_t>(std::max(0, group))];
  if (g.place_slot_count == 0) return g.place_target;
  const std::uint32_t n = std::min<std::uint32_t>(g.place_slot_count, static_cast<std::uint32_t>(kMaxPlaceSlots));
  return g.place_slots[placed_[static_cast<std::size_t>(std::max(0, group))] % n];
}

}  // namespace grasp::control
