// The task FSM: lifecycle (start/stop/clear_fault), the tick (fault, HOLD, the command and the
// output) and the dispatch to the active states' handlers, with the steps they share. The
// handlers live by phase in task_states_seek.cpp (SEARCH, ALIGN, APPROACH) and
// task_states_carry.cpp (GRASP, LIFT, PLACE, RELEASE).
#include "grasp/control/task_controller.hpp"

#include <algorithm>
#include <cmath>

#include "grasp/control/config.hpp"
#include "task_constants.hpp"

namespace grasp::control {
namespace {

using task_detail::kReachTolerance;

bool is_active(TaskState s) noexcept {
  switch (s) {
    case TaskState::kSearch:
    case TaskState::kAlign:
    case TaskState::kApproach:
    case TaskState::kGrasp:
    case TaskState::kLift:
    case TaskState::kPlace:
    case TaskState::kRelease:
      return true;
    default:
      return false;
  }
}

bool is_seeking(TaskState s) noexcept {
  return s == TaskState::kSearch || s == TaskState::kAlign || s == TaskState::kApproach;
}

}  // namespace

std::string_view to_string(TaskState s) noexcept {
  switch (s) {
    case TaskState::kIdle:
      return "IDLE";
    case TaskState::kSearch:
      return "SEARCH";
    case TaskState::kAlign:
      return "ALIGN";
    case TaskState::kApproach:
      return "APPROACH";
    case TaskState::kGrasp:
      return "GRASP";
    case TaskState::kLift:
      return "LIFT";
    case TaskState::kPlace:
      return "PLACE";
    case TaskState::kRelease:
      return "RELEASE";
    case TaskState::kDone:
      return "DONE";
    case TaskState::kHold:
      return "HOLD";
    case TaskState::kFault:
      return "FAULT";
  }
  return "?";
}

std::string_view to_string(FaultCode f) noexcept {
  switch (f) {
    case FaultCode::kNone:
      return "none";
    case FaultCode::kServo:
      return "servo";
    case FaultCode::kCamera:
      return "camera";
    case FaultCode::kEmergencyStop:
      return "emergency_stop";
    case FaultCode::kShutdown:
      return "shutdown";
    case FaultCode::kOther:
      return "other";
  }
  return "?";
}

TaskController::TaskController(const ControlConfig& cfg)
    : fsm_(cfg.fsm),
      arm_(cfg.arm),
      controller_(cfg.controller),
      selector_(cfg.selection),
      search_(cfg.fsm),
      memory_(cfg.fsm) {
  commanded_ = arm_.home_pose();
  target_ = commanded_;
}

bool TaskController::start(const Task& task, std::int64_t now_us) noexcept {
  if (state_ == TaskState::kFault || !is_valid_task(task)) return false;
  if (holds_object()) {
    // Task switch: an object in (or closing in) the claw is first placed where the task it was
    // picked for puts it; the new task begins after its release (finish_release). Switching now
    // would send the arm to SEARCH, which opens the claw wherever the arm is.
    pending_task_ = task;
    switch_pending_ = true;
    return true;
  }
  begin_task(task, now_us);
  return true;
}

bool TaskController::is_valid_task(const Task& task) noexcept {
  if (task.group_count == 0 || task.group_count > kMaxGroups) return false;
  for (std::uint32_t g = 0; g < task.group_count; ++g) {
    const GantryTarget& p = task.groups[g].place_target;
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m)) return false;
    if (task.groups[g].place_slot_count > kMaxPlaceSlots) return false;
    for (std::uint32_t k = 0; k < task.groups[g].place_slot_count; ++k) {
      const GantryTarget& q = task.groups[g].place_slots[k];
      if (!std::isfinite(q.x_m) || !std::isfinite(q.y_m) || !std::isfinite(q.z_m)) return false;
    }
  }
  return true;
}

bool TaskController::holds_object() const noexcept {
  const TaskState s = state_ == TaskState::kHold ? resume_state_ : state_;
  return carrying_ || s == TaskState::kGrasp;
}

void TaskController::begin_task(const Task& task, std::int64_t now_us) noexcept {
  switch_pending_ = false;
  task_ = task;
  memory_.clear();
  acquired_us_ = -1;
  placed_.fill(0);
  resolved_ = 0;
  placed_total_ = 0;
  missed_frames_ = 0;
  carrying_ = false;
  hold_safe_ = false;
  active_group_ = -1;
  search_.reset();
  grasp_retries_ = 0;
  station_advance_pending_ = false;
  task_started_us_ = now_us;
  // Already standing at the first station: frames from now on show it.
  if (gantry_at_station()) search_.settled_at(now_us);
  last_frame_us_ = -1;  // a restarted (e.g. simulated) clock must not hide new frames
  history_count_ = 0;   // ... nor pose samples from the old one
  enter_search(now_us);
}

void TaskController::stop() noexcept {
  if (state_ == TaskState::kFault) return;  // only clear_fault() leaves FAULT
  state_ = TaskState::kIdle;
  resume_state_ = TaskState::kIdle;
  target_ = arm_.home_pose();
  has_target_ = false;
  carrying_ = false;
  hold_safe_ = false;
  switch_pending_ = false;
  selector_.reset();
}

bool TaskController::clear_fault() noexcept {
  if (state_ != TaskState::kFault || fault_input_) return false;
  state_ = TaskState::kIdle;
  fault_ = FaultCode::kNone;
  target_ = commanded_;  // stay at the safe pose until told otherwise
  return true;
}

void TaskController::enter(TaskState s, std::int64_t now_us) noexcept {
  state_ = s;
  state_entered_us_ = now_us;
  phase_ = 0;
  phase_started_us_ = -1;
}

void TaskController::enter_search(std::int64_t now_us) noexcept {
  enter(TaskState::kSearch, now_us);
  selector_.reset();
  controller_.reset();
  has_target_ = false;
  lost_frames_ = 0;
  aligned_frames_ = 0;
  // A gantry that has not left the station since it settled there stays trusted (say, after
  // HOLD or a lost target in ALIGN); otherwise SEARCH re-reaches and settles first. The sweep
  // restarts from mid-range now.
  search_.restart_sweep(now_us);
}

void TaskController::enter_done(std::int64_t now_us) noexcept {
  enter(TaskState::kDone, now_us);
  has_target_ = false;
}

void TaskController::latch_fault(FaultCode f, std::int64_t now_us) noexcept {
  fault_ = f;
  enter(TaskState::kFault, now_us);
  has_target_ = false;
  carrying_ = false;
  hold_safe_ = false;
  switch_pending_ = false;  // a task that was waiting for the carry does not start after a fault
  selector_.reset();
}

void TaskController::command_safe_pose() noexcept {
  const double claw = commanded_[idx(Joint::kClaw)];
  target_ = arm_.safe_pose();
  if (fsm_.safe_pose_keeps_claw) target_[idx(Joint::kClaw)] = claw;
}

void TaskController::run_hold(bool fresh, std::int64_t now_us) noexcept {
  if (fresh) {
    TaskState s = resume_state_;
    // After the safe pose the image no longer matches the aligned pose: look again.
    if (hold_safe_ && (s == TaskState::kAlign || s == TaskState::kApproach)) s = TaskState::kSearch;
    hold_safe_ = false;
    if (s == TaskState::kSearch) {
      enter_search(now_us);
    } else {
      enter(s, now_us);
    }
  } else if (now_us - state_entered_us_ >= fsm_.hold_timeout_us) {
    hold_safe_ = true;
    command_safe_pose();
  }
}

TickOutput TaskController::step(const TickInput& in) noexcept {
  TickOutput out;
  const std::int64_t now = in.now_us;
  if (!initialized_) {
    // Start from where the servos are, if the backend can tell, so the first moves obey
    // the slew limit relative to the real pose.
    commanded_ = in.has_feedback ? arm_.clamp_to_limits(in.feedback, arm_.home_pose()) : arm_.home_pose();
    if (state_ == TaskState::kIdle) target_ = commanded_;
    initialized_ = true;
  }

  fault_input_ = in.fault != FaultCode::kNone;
  if (fault_input_ && state_ != TaskState::kFault) latch_fault(in.fault, now);

  // A capture time in the future means the clocks disagree: trust nothing from it.
  const std::int64_t age_us = in.detections.has_frame() ? now - in.detections.capture_us : -1;
  const bool stale = !in.detections.has_frame() || age_us < 0 || age_us > fsm_.stale_after_us;
  const bool link_down = !in.link_up;
  if (stale) out.flags |= kFlagStale;
  if (link_down) out.flags |= kFlagLinkDown;
  const bool new_frame = !stale && in.detections.capture_us > last_frame_us_;

  if (is_active(state_) && (stale || link_down)) {
    resume_state_ = state_;
    enter(TaskState::kHold, now);
    hold_safe_ = false;
    target_ = commanded_;  // stop where we are
  }
  if (state_ == TaskState::kHold) run_hold(!stale && !link_down, now);
  if (is_active(state_)) run_active(in, new_frame, out);

  if (state_ == TaskState::kFault) {
    command_safe_pose();
  } else if (state_ == TaskState::kDone) {
    target_ = arm_.home_pose();
  }

  bool slew_limited = false, joint_limited = false;
  commanded_ = arm_.slew_toward(commanded_, target_, slew_limited, joint_limited);
  finish_tick(now, slew_limited, joint_limited, out);
  return out;
}

void TaskController::finish_tick(std::int64_t now_us, bool slew_limited, bool joint_limited, TickOutput& out) noexcept {
  if (search_.ready() && !gantry_at_station()) search_.left();  // it moved away
  record_pose(now_us);
  if (slew_limited) out.flags |= kFlagSlewLimited;
  if (joint_limited) out.flags |= kFlagJointLimited;
  if (state_ == TaskState::kFault || (state_ == TaskState::kHold && hold_safe_)) out.flags |= kFlagSafePose;
  if (selector_.locked()) out.flags |= kFlagLocked;

  out.joints = commanded_;
  out.pulses_us = arm_.joints_to_pulses_us(commanded_);
  out.actuator_count = arm_.actuator_count();
  out.state = state_;
  out.resume_state = resume_state_;
  out.fault = fault_;
  out.has_target = has_target_;
  out.target = target_obs_;
  out.missed_frames = static_cast<std::uint32_t>(missed_frames_);
  out.placed_total = placed_total_;
  out.station = search_.station();
  out.grasp_retries = static_cast<std::uint32_t>(grasp_retries_);
  out.objects_given_up = memory_.given_up_count();
}

void TaskController::run_active(const TickInput& in, bool new_frame, TickOutput& out) noexcept {
  if (state_ == TaskState::kSearch) reach_station(in.now_us, out);
  const Sighting seen = observe(in, new_frame, out);
  if (ends_by_similarity(in, out)) return;
  switch (state_) {
    case TaskState::kSearch:
      on_search(in, seen, out);
      return;
    case TaskState::kAlign:
      on_align(in, seen, out);
      return;
    case TaskState::kApproach:
      on_approach(in, seen, out);
      return;
    case TaskState::kGrasp:
      on_grasp(in, out);
      return;
    case TaskState::kLift:
      on_lift(in, seen.new_frame, out);
      return;
    case TaskState::kPlace:
      on_place(in.now_us);
      return;
    case TaskState::kRelease:
      on_release(in.now_us, out);
      return;
    default:
      return;
  }
}

TaskController::Sighting TaskController::observe(const TickInput& in, bool new_frame, TickOutput& out) noexcept {
  Sighting seen;
  seen.new_frame = new_frame;
  // In SEARCH only frames captured at the station, after it settled, describe what is there.
  seen.usable = state_ != TaskState::kSearch || search_.shows_station(in.detections.capture_us);
  if (!new_frame) return seen;
  if (fsm_.latency_compensation && selector_.locked() && last_frame_us_ >= 0 &&
      (state_ == TaskState::kAlign || state_ == TaskState::kApproach)) {
    // Where our own turning since the last frame moved the locked target in the image:
    // a turn that centres a box at error e is s·F·e degrees (F = the field of view).
    const PoseSample a = pose_at(last_frame_us_);
    const PoseSample b = pose_at(in.detections.capture_us);
    const ControllerConfig& cc = controller_.config();
    selector_.shift_lock(-cc.s_yaw * (b.yaw_deg - a.yaw_deg) / fsm_.camera_hfov_deg,
                         -cc.s_pitch * (b.pitch_deg - a.pitch_deg) / fsm_.camera_vfov_deg);
  }
  last_frame_us_ = in.detections.capture_us;
  out.flags |= kFlagNewFrame;
  const std::uint32_t n = std::min<std::uint32_t>(in.detections.count, kMaxObservations);
  for (std::uint32_t i = 0; i < n; ++i) {
    const Observation& o = in.detections.items[i];
    if (!is_valid_observation(o) || o.group >= task_.group_count) out.flags |= kFlagRejectedObservation;
  }
  if (!is_seeking(state_) || !seen.usable) return seen;
  // Given-up objects are not candidates while looking for or centring on one (in APPROACH the
  // gantry has moved off the station height, and table points need the gantry at capture).
  const DetectionFrame* frame = &in.detections;
  DetectionFrame kept;
  if (memory_.enabled() && memory_.size() > 0 && state_ != TaskState::kApproach) {
    out.ignored_observations =
        memory_.drop_given_up(in.detections, kept, view_at(in.detections.capture_us), search_.station());
    frame = &kept;
  }
  seen.sel = selector_.select(*frame, eligible_groups());
  if (seen.sel) {
    // A sighting alone does not make the station non-empty: a one-frame false positive would
    // restart the count for ever. confirm_target() does, once the arm has centred on it.
    has_target_ = true;
    target_obs_ = seen.sel->target;
    if (seen.sel->switched) out.flags |= kFlagTargetSwitched;
  } else {
    ++missed_frames_;
    has_target_ = false;
  }
  return seen;
}

bool TaskController::ends_by_similarity(const TickInput& in, TickOutput& out) noexcept {
  // Paper: the task ends when the host's similarity reaches τ_S. Only an S measured
  // after this task started counts, and never while an object is in the claw.
  const bool reached_tau = is_seeking(state_) && in.has_similarity && std::isfinite(in.similarity) &&
                           in.similarity_us >= task_started_us_ && in.similarity >= fsm_.tau_similarity;
  if (!reached_tau) return false;
  out.flags |= kFlagTerminatedBySimilarity;
  enter_done(in.now_us);
  return true;
}

bool TaskController::settled(bool ok, std::int64_t dwell_us, std::int64_t now_us) noexcept {
  if (!ok) {
    phase_started_us_ = -1;
    return false;
  }
  if (phase_started_us_ < 0) phase_started_us_ = now_us;
  return now_us - phase_started_us_ >= dwell_us;
}

bool TaskController::reached(const JointVector& target, std::initializer_list<Joint> joints) const noexcept {
  for (Joint j : joints) {
    if (std::fabs(commanded_[idx(j)] - target[idx(j)]) > kReachTolerance) return false;
  }
  return true;
}

bool TaskController::gantry_at_station() const noexcept {
  const GantryTarget& st = search_.station_target();
  JointVector at = commanded_;
  at[idx(Joint::kGantryX)] = st.x_m;
  at[idx(Joint::kGantryY)] = st.y_m;
  at[idx(Joint::kGantryZ)] = st.z_m;
  at = arm_.clamp_to_limits(at, commanded_);
  return reached(at, {Joint::kGantryX, Joint::kGantryY, Joint::kGantryZ});
}

GroupMask TaskController::eligible_groups() const noexcept {
  const GroupMask all = task_.group_count >= 32 ? ~GroupMask{0} : ((GroupMask{1} << task_.group_count) - 1);
  return all & ~resolved_;
}

bool TaskController::any_unresolved() const noexcept { return eligible_groups() != 0; }

void TaskController::apply_increment(const RpyIncrement& inc) noexcept {
  target_[idx(Joint::kYaw)] += inc.d_yaw_deg;
  target_[idx(Joint::kPitch)] += inc.d_pitch_deg;
  // Clamp the setpoint itself so it cannot wind up beyond a joint limit.
  target_ = arm_.clamp_to_limits(target_, commanded_);
}

void TaskController::apply_increment_at(const RpyIncrement& inc, std::int64_t capture_us) noexcept {
  if (!fsm_.latency_compensation) {
    apply_increment(inc);
    return;
  }
  const PoseSample p = pose_at(capture_us);
  target_[idx(Joint::kYaw)] = p.yaw_deg + inc.d_yaw_deg;
  target_[idx(Joint::kPitch)] = p.pitch_deg + inc.d_pitch_deg;
  target_ = arm_.clamp_to_limits(target_, commanded_);
}

void TaskController::record_pose(std::int64_t now_us) noexcept {
  history_[history_head_] = PoseSample{now_us, commanded_[idx(Joint::kYaw)], commanded_[idx(Joint::kPitch)]};
  history_head_ = (history_head_ + 1) % kPoseHistory;
  history_count_ = std::min(history_count_ + 1, kPoseHistory);
}

TaskController::PoseSample TaskController::pose_at(std::int64_t t_us) const noexcept {
  if (history_count_ == 0) {
    return PoseSample{t_us, commanded_[idx(Joint::kYaw)], commanded_[idx(Joint::kPitch)]};
  }
  PoseSample best = history_[(history_head_ + kPoseHistory - history_count_) % kPoseHistory];  // oldest
  for (std::size_t k = 1; k <= history_count_; ++k) {
    const PoseSample& p = history_[(history_head_ + kPoseHistory - k) % kPoseHistory];
    if (p.t_us <= t_us) return p;
  }
  return best;
}

ArmView TaskController::view_at(std::int64_t capture_us) const noexcept {
  const PoseSample p = pose_at(capture_us);
  ArmView view = arm_view(commanded_, controller_.config());
  view.yaw_deg = p.yaw_deg;
  view.pitch_deg = p.pitch_deg;
  return view;
}

}  // namespace grasp::control
