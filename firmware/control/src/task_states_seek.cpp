// The task FSM's seeking states: SEARCH (reach a station, sweep yaw), ALIGN (centre on the
// target) and APPROACH (close in on it, with the work-surface stop and the quarter turn), and the
// station bookkeeping they share. See task_controller.hpp for the transitions.
#include <algorithm>
#include <cmath>

#include "grasp/control/task_controller.hpp"
#include "task_constants.hpp"

namespace grasp::control {

using task_detail::kClawOpen;
using task_detail::kDegToRad;
using task_detail::kReachTolerance;

void TaskController::reach_station(std::int64_t now_us, TickOutput& out) noexcept {
  const GantryTarget& st = search_.station_target();
  target_[idx(Joint::kGantryX)] = st.x_m;
  target_[idx(Joint::kGantryY)] = st.y_m;
  target_[idx(Joint::kGantryZ)] = st.z_m;
  target_[idx(Joint::kPitch)] = search_.pitch_deg();
  target_ = arm_.clamp_to_limits(target_, commanded_);
  // Settled once the gantry is there and the camera tilted back to the search pitch (after an
  // approach that corrected pitch, frames on the way show the wrong place too).
  if (!search_.ready() && settled(reached(target_, {Joint::kGantryX, Joint::kGantryY, Joint::kGantryZ, Joint::kPitch}),
                                  fsm_.settle_us, now_us)) {
    search_.settled_at(now_us);
    phase_started_us_ = -1;
  }
  if (search_.ready()) out.flags |= kFlagStationReady;
  // Back in SEARCH without a delivery: the attempt at the object worked on has ended (before this
  // frame's selection, which must not keep that object as a candidate any more).
  if (memory_.end_attempt(search_.station())) out.flags |= kFlagObjectGivenUp;
}

void TaskController::on_search(const TickInput& in, const Sighting& seen, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;
  if (search_.timed_out(now)) {
    station_exhausted(now, out);
    return;
  }
  // The sweep starts (mid-range) once the gantry has settled at the station.
  target_[idx(Joint::kYaw)] = search_.sweep_yaw_at(now);
  target_[idx(Joint::kPitch)] = search_.pitch_deg();
  target_[idx(Joint::kClaw)] = kClawOpen;
  if (!seen.new_frame || !seen.usable) return;
  if (seen.sel) {
    acquire(in, *seen.sel);
    on_align(in, seen, out);  // the frame that found the target is ALIGN's first
  } else if (missed_frames_ >= fsm_.terminate_missed_frames) {
    station_exhausted(now, out);
  }
}

void TaskController::acquire(const TickInput& in, const Selection& sel) noexcept {
  const std::int64_t capture_us = in.detections.capture_us;
  // The box was measured from where the sweep was when the frame was captured, one detection
  // latency ago: go back there, so ALIGN corrects from the pose it describes.
  enter(TaskState::kAlign, in.now_us);
  target_ = commanded_;
  if (capture_us >= search_.sweep_start_us()) {
    target_[idx(Joint::kYaw)] = search_.sweep_yaw_at(capture_us);
    target_ = arm_.clamp_to_limits(target_, commanded_);
  }  // else captured before this sweep began (e.g. frozen in HOLD): the pose is unchanged
  controller_.reset();
  aligned_frames_ = 0;
  lost_frames_ = 0;
  open_loop_adjusted_ = false;
  if (memory_.enabled()) memory_.acquire(sel.target, view_at(capture_us));
  acquired_us_ = in.now_us;
}

void TaskController::on_align(const TickInput& in, const Sighting& seen, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;
  if (object_timed_out(now)) return;
  if (search_.timed_out(now)) {
    station_exhausted(now, out);
    return;
  }
  if (!seen.new_frame) return;
  if (!seen.sel) {
    if (++lost_frames_ >= fsm_.lost_frames) {
      // Lost before it was centred on: if that makes N frames without a confirmed object,
      // the station is empty (sightings that keep flickering never reach SEARCH's own check).
      if (missed_frames_ >= fsm_.terminate_missed_frames) {
        station_exhausted(now, out);
      } else {
        enter_search(now);
      }
    }
    return;
  }
  const Box& box = seen.sel->target.box;
  lost_frames_ = 0;
  if (fsm_.open_loop) {
    if (!open_loop_adjusted_) {
      out.increment = controller_.one_shot(box.cx, box.cy);
      apply_increment_at(out.increment, in.detections.capture_us);
      open_loop_adjusted_ = true;
    }
    confirm_target();
    enter(TaskState::kApproach, now);
    return;
  }
  out.increment = controller_.update(box.cx, box.cy);
  apply_increment_at(out.increment, in.detections.capture_us);
  // Centred on the raw error, not the deadbanded one: with δ = 0 the deadbanded error is
  // never exactly zero under sensor noise.
  const bool centred =
      std::fabs(out.increment.ex) < fsm_.align_tolerance && std::fabs(out.increment.ey) < fsm_.align_tolerance;
  aligned_frames_ = centred ? aligned_frames_ + 1 : 0;
  if (aligned_frames_ >= fsm_.align_frames) {
    confirm_target();
    enter(TaskState::kApproach, now);
  }
}

void TaskController::on_approach(const TickInput& in, const Sighting& seen, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;
  if (object_timed_out(now)) return;
  if (phase_ == 1) {
    // Quarter turn under way: wait until yaw and gantry are there, then for a frame captured
    // after it (earlier frames show the old orientation and their pose history would pull
    // the arm back).
    if (settled(reached(target_, {Joint::kYaw, Joint::kGantryX, Joint::kGantryY}), fsm_.settle_us, now)) {
      phase_ = 2;
      phase_started_us_ = -1;
      turn_done_us_ = now;
      selector_.reset();  // the lock's remembered box is from before the turn
      controller_.reset();
    }
    return;
  }
  if (!seen.new_frame) return;
  if (phase_ == 2) {
    if (in.detections.capture_us < turn_done_us_) return;
    phase_ = 3;
  }
  if (!seen.sel) {
    if (++lost_frames_ >= fsm_.lost_frames) enter_search(now);
    return;
  }
  const Selection& sel = *seen.sel;
  lost_frames_ = 0;
  if (!fsm_.open_loop) {
    out.increment = controller_.update(sel.target.box.cx, sel.target.box.cy);
    apply_increment_at(out.increment, in.detections.capture_us);
  }
  // Work-surface stop: the jaws' height from the commanded joints.
  const int axis = idx(fsm_.approach_axis);
  const double floor_axis =
      fsm_.approach_floor_jaw_z_m + fsm_.jaw_reach_m * std::sin(commanded_[idx(Joint::kPitch)] * kDegToRad);
  const bool at_floor = fsm_.approach_floor_enabled && commanded_[axis] <= floor_axis + kReachTolerance;
  const bool close = is_close(sel.target.box, fsm_.tau_close) || at_floor;
  if (close && phase_ == 0 && fsm_.orient_aspect > 0.0 && sel.target.box.w >= fsm_.orient_aspect * sel.target.box.h &&
      start_quarter_turn(out)) {
    return;
  }
  if (close) {
    out.flags |= kFlagClose;
    begin_grasp(sel, now);
    return;
  }
  step_approach_axis(sel, floor_axis, now, out);
}

bool TaskController::start_quarter_turn(TickOutput& out) noexcept {
  // The object lies along the jaws: turn yaw 90 deg about the jaw midpoint J. Seen from
  // above the jaws are r = jaw_reach * cos(pitch) ahead of the pivot G along
  // (-sin yaw, cos yaw) (+yaw turns left), so G' = J - r * (-sin yaw', cos yaw').
  const double yaw = commanded_[idx(Joint::kYaw)];
  const JointLimits& yl = arm_.limits(Joint::kYaw);
  const double turned = yaw + 90.0 <= yl.max && (yaw <= 0.0 || yaw - 90.0 < yl.min) ? yaw + 90.0 : yaw - 90.0;
  if (turned < yl.min || turned > yl.max) return false;  // no room either way: close as it is
  const double r = fsm_.jaw_reach_m * std::cos(commanded_[idx(Joint::kPitch)] * kDegToRad);
  const double jx = commanded_[idx(Joint::kGantryX)] - r * std::sin(yaw * kDegToRad);
  const double jy = commanded_[idx(Joint::kGantryY)] + r * std::cos(yaw * kDegToRad);
  target_ = commanded_;
  target_[idx(Joint::kYaw)] = turned;
  target_[idx(Joint::kGantryX)] = jx + r * std::sin(turned * kDegToRad);
  target_[idx(Joint::kGantryY)] = jy - r * std::cos(turned * kDegToRad);
  target_ = arm_.clamp_to_limits(target_, commanded_);
  out.flags |= kFlagQuarterTurn;
  phase_ = 1;
  phase_started_us_ = -1;
  return true;
}

void TaskController::step_approach_axis(const Selection& sel, double floor_axis, std::int64_t now_us,
                                        TickOutput& out) noexcept {
  const int axis = idx(fsm_.approach_axis);
  const JointLimits& l = arm_.limits(fsm_.approach_axis);
  double want = target_[axis] + fsm_.approach_step_per_frame;
  if (fsm_.approach_floor_enabled) want = std::max(want, floor_axis);  // never below the surface
  if (!(want < l.min || want > l.max)) {
    target_[axis] = want;
    return;
  }
  // The axis is at its end of travel: grasp from as close as we can get.
  const double end = want < l.min ? l.min : l.max;
  target_[axis] = end;
  if (std::fabs(commanded_[axis] - end) > kReachTolerance) return;
  out.flags |= kFlagApproachExhausted;
  if (fsm_.grasp_when_exhausted) {
    begin_grasp(sel, now_us);
    return;
  }
  // Out of reach from here: raise (RELEASE with an open claw). With the object memory the object
  // is given up at this station and the sweep goes on here (others may be in reach); without it,
  // the next station (this one would find the same object again).
  carrying_ = false;
  if (memory_.enabled() && memory_.current() >= 0) {
    memory_.give_up_current(search_.station(), /*from_this_station_only=*/true);
  } else {
    station_advance_pending_ = true;
  }
  enter(TaskState::kRelease, now_us);
}

bool TaskController::object_timed_out(std::int64_t now_us) noexcept {
  if (fsm_.object_timeout_us <= 0 || acquired_us_ < 0 || now_us - acquired_us_ < fsm_.object_timeout_us) return false;
  // Not grasped in time (never centred, never close): give this object up from this station
  // (another may see or reach it better), look for others.
  memory_.give_up_current(search_.station(), /*from_this_station_only=*/true);
  enter_search(now_us);
  return true;
}

void TaskController::confirm_target() noexcept {
  // Centred on it: there is something at this station. An attempt at the object begins.
  missed_frames_ = 0;
  search_.not_empty();
  memory_.begin_attempt();
}

bool TaskController::station_exhausted(std::int64_t now_us, TickOutput& out) noexcept {
  grasp_retries_ = 0;
  if (search_.mark_empty()) {
    out.flags |= kFlagTerminatedByMissedFrames;
    enter_done(now_us);
    return true;
  }
  missed_frames_ = 0;
  out.flags |= kFlagStationChanged;
  enter_search(now_us);
  return false;
}

}  // namespace grasp::control
