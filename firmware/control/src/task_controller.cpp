#include "grasp/control/task_controller.hpp"

#include <algorithm>
#include <cmath>

#include "grasp/control/config.hpp"

namespace grasp::control {
namespace {

constexpr double kClawOpen = 0.0;
constexpr double kClawClosed = 1.0;
constexpr double kReachTolerance = 1e-9;
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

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

// Triangle wave in [0,1] with period 1; phase 0.25 gives 0.5 so a scan starts mid-sweep.
double triangle(double phase) noexcept {
  double p = phase - std::floor(phase);
  return p < 0.5 ? 2.0 * p : 2.0 - 2.0 * p;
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
    : fsm_(cfg.fsm), arm_(cfg.arm), controller_(cfg.controller), selector_(cfg.selection) {
  commanded_ = arm_.home_pose();
  target_ = commanded_;
}

bool TaskController::start(const Task& task, std::int64_t now_us) noexcept {
  if (state_ == TaskState::kFault || task.group_count == 0 || task.group_count > kMaxGroups) return false;
  for (std::uint32_t g = 0; g < task.group_count; ++g) {
    const GantryTarget& p = task.groups[g].place_target;
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m)) return false;
    if (task.groups[g].place_slot_count > kMaxPlaceSlots) return false;
    for (std::uint32_t k = 0; k < task.groups[g].place_slot_count; ++k) {
      const GantryTarget& q = task.groups[g].place_slots[k];
      if (!std::isfinite(q.x_m) || !std::isfinite(q.y_m) || !std::isfinite(q.z_m)) return false;
    }
  }
  task_ = task;
  object_count_ = 0;
  object_next_ = 0;
  current_object_ = -1;
  acquired_us_ = -1;
  objects_given_up_ = 0;
  placed_.fill(0);
  resolved_ = 0;
  placed_total_ = 0;
  missed_frames_ = 0;
  carrying_ = false;
  hold_safe_ = false;
  active_group_ = -1;
  station_ = 0;
  empty_stations_ = 0;
  station_since_us_ = -1;
  grasp_retries_ = 0;
  station_advance_pending_ = false;
  task_started_us_ = now_us;
  // Already standing at the first station: frames from now on show it.
  station_ready_us_ = gantry_at_station() ? now_us : -1;
  if (station_ready_us_ >= 0) station_since_us_ = now_us;
  last_frame_us_ = -1;  // a restarted (e.g. simulated) clock must not hide new frames
  history_count_ = 0;   // ... nor pose samples from the old one
  enter_search(now_us);
  return true;
}

void TaskController::stop() noexcept {
  if (state_ == TaskState::kFault) return;  // only clear_fault() leaves FAULT
  state_ = TaskState::kIdle;
  resume_state_ = TaskState::kIdle;
  target_ = arm_.home_pose();
  has_target_ = false;
  carrying_ = false;
  hold_safe_ = false;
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
  // HOLD or a lost target in ALIGN); otherwise SEARCH re-reaches and settles first. The scan
  // restarts from mid-range now.
  sweep_start_us_ = now_us;
}

bool TaskController::gantry_at_station() const noexcept {
  const GantryTarget& st = station_target();
  JointVector at = commanded_;
  at[idx(Joint::kGantryX)] = st.x_m;
  at[idx(Joint::kGantryY)] = st.y_m;
  at[idx(Joint::kGantryZ)] = st.z_m;
  at = arm_.clamp_to_limits(at, commanded_);
  return reached(at, {Joint::kGantryX, Joint::kGantryY, Joint::kGantryZ});
}

double TaskController::sweep_yaw_at(std::int64_t t_us) const noexcept {
  // Triangle wave from mid-range, starting at sweep_start_us_ with the gantry settled at the
  // station; before that (travelling) the scan holds mid-range.
  const double dt_us =
      station_ready_us_ < 0 || t_us < sweep_start_us_ ? 0.0 : static_cast<double>(t_us - sweep_start_us_);
  const double tri = triangle(dt_us / static_cast<double>(fsm_.search_period_us) + 0.25);
  return fsm_.search_yaw_min_deg + (fsm_.search_yaw_max_deg - fsm_.search_yaw_min_deg) * tri;
}

std::uint32_t TaskController::station_count() const noexcept {
  return fsm_.search_station_count == 0
             ? 1u
             : std::min<std::uint32_t>(fsm_.search_station_count, static_cast<std::uint32_t>(kMaxSearchStations));
}

const GantryTarget& TaskController::station_target() const noexcept {
  return fsm_.search_station_count == 0 ? fsm_.search_position : fsm_.search_stations[station_ % station_count()];
}

bool TaskController::station_exhausted(std::int64_t now_us, TickOutput& out) noexcept {
  ++empty_stations_;
  grasp_retries_ = 0;
  if (empty_stations_ >= station_count()) {
    out.flags |= kFlagTerminatedByMissedFrames;
    enter(TaskState::kDone, now_us);
    has_target_ = false;
    return true;
  }
  missed_frames_ = 0;
  station_ = (station_ + 1) % station_count();
  station_since_us_ = -1;
  station_ready_us_ = -1;  // the station's clock starts when the gantry has settled there
  out.flags |= kFlagStationChanged;
  enter_search(now_us);
  return false;
}

void TaskController::grasp_missed(std::int64_t now_us, TickOutput& out) noexcept {
  out.flags |= kFlagGraspMissed;
  carrying_ = false;
  // Retry here a bounded number of times; after that the station is given up once the claw
  // is open again (an object that cannot be picked from here may be from another station).
  if (++grasp_retries_ > fsm_.max_grasp_retries) station_advance_pending_ = true;
  enter(TaskState::kRelease, now_us);
}

CameraMount camera_mount(const FsmConfig& f) noexcept {
  return CameraMount{f.camera_forward_m, f.camera_up_m, f.camera_tilt_deg, f.camera_hfov_deg, f.camera_vfov_deg};
}

ArmView arm_view(const JointVector& q, const ControllerConfig& c) noexcept {
  ArmView v;
  v.x_m = q[idx(Joint::kGantryX)];
  v.y_m = q[idx(Joint::kGantryY)];
  v.z_m = q[idx(Joint::kGantryZ)];
  v.yaw_deg = q[idx(Joint::kYaw)];
  v.pitch_deg = q[idx(Joint::kPitch)];
  v.s_yaw = c.s_yaw;
  v.s_pitch = c.s_pitch;
  return v;
}

std::optional<Eigen::Vector2d> TaskController::table_point_of(const Box& box, std::int64_t capture_us) const noexcept {
  // SEARCH and ALIGN keep the gantry at the station, so its commanded position is the one at
  // capture; yaw and pitch come from the pose history.
  const PoseSample p = pose_at(capture_us);
  ArmView view = arm_view(commanded_, controller_.config());
  view.yaw_deg = p.yaw_deg;
  view.pitch_deg = p.pitch_deg;
  return table_point(view, camera_mount(fsm_), box.cx, box.cy, fsm_.table_z_m);
}

std::uint32_t TaskController::drop_given_up(const DetectionFrame& in, DetectionFrame& out, int keep) const noexcept {
  out.capture_us = in.capture_us;
  out.count = 0;
  std::uint32_t dropped = 0;
  const std::uint32_t n = std::min<std::uint32_t>(in.count, kMaxObservations);
  const double r2 = fsm_.object_match_m * fsm_.object_match_m;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Observation& o = in.items[i];
    bool given_up = false;
    const std::optional<Eigen::Vector2d> at =
        is_valid_observation(o) ? table_point_of(o.box, in.capture_us) : std::nullopt;
    for (std::size_t k = 0; at && k < object_count_ && !given_up; ++k) {
      const ObjectRecord& r = objects_[k];
      if (static_cast<int>(k) == keep || r.group != o.group || !given_up_here(r)) continue;
      given_up = (*at - r.at_m).squaredNorm() <= r2;
    }
    if (given_up) {
      ++dropped;
    } else {
      out.items[out.count++] = o;
    }
  }
  return dropped;
}

int TaskController::find_object(const Observation& o, std::int64_t capture_us) noexcept {
  const std::optional<Eigen::Vector2d> at = table_point_of(o.box, capture_us);
  if (!at) return -1;
  int best = -1;
  double best_d2 = fsm_.object_match_m * fsm_.object_match_m;
  for (std::size_t k = 0; k < object_count_; ++k) {
    const ObjectRecord& r = objects_[k];
    if (r.group != o.group) continue;
    const double d2 = (*at - r.at_m).squaredNorm();
    if (d2 <= best_d2) {
      best = static_cast<int>(k);
      best_d2 = d2;
    }
  }
  if (best >= 0) return best;
  // New object. When the table is full, a record never attempted (a sighting that was never
  // centred, often a false positive) is overwritten first, else the oldest: the cost is at
  // most max_object_attempts more tries at an object already given up.
  std::size_t slot = object_count_;
  if (object_count_ < kMaxObjectRecords) {
    ++object_count_;
  } else {
    slot = object_next_;
    for (std::size_t k = 0; k < kMaxObjectRecords; ++k) {
      const std::size_t i = (object_next_ + k) % kMaxObjectRecords;
      if (objects_[i].attempts == 0) {
        slot = i;
        break;
      }
    }
    object_next_ = (slot + 1) % kMaxObjectRecords;
  }
  objects_[slot] = ObjectRecord{o.group, *at, 0, 0};
  return static_cast<int>(slot);
}

void TaskController::confirm_target() noexcept {
  // Centred on it: there is something at this station. An attempt at the object begins.
  missed_frames_ = 0;
  empty_stations_ = 0;
  if (current_object_ >= 0) ++objects_[static_cast<std::size_t>(current_object_)].attempts;
}

bool TaskController::given_up_here(const ObjectRecord& r) const noexcept {
  return r.attempts >= fsm_.max_object_attempts || (r.unreachable_from & (1u << station_)) != 0;
}

void TaskController::give_up_current(bool from_this_station_only) noexcept {
  if (fsm_.max_object_attempts <= 0 || current_object_ < 0) return;
  ObjectRecord& r = objects_[static_cast<std::size_t>(current_object_)];
  if (from_this_station_only) {
    r.unreachable_from |= 1u << station_;
  } else {
    r.attempts = std::max(r.attempts, fsm_.max_object_attempts);
  }
}

void TaskController::end_attempt(TickOutput& out) noexcept {
  if (current_object_ < 0) return;
  if (fsm_.max_object_attempts > 0 && given_up_here(objects_[static_cast<std::size_t>(current_object_)])) {
    ++objects_given_up_;
    out.flags |= kFlagObjectGivenUp;
  }
  current_object_ = -1;
}

const GantryTarget& TaskController::place_target_for(int group) const noexcept {
  const GroupTask& g = task_.groups[static_cast<std::size_t>(std::max(0, group))];
  if (g.place_slot_count == 0) return g.place_target;
  const std::uint32_t n = std::min<std::uint32_t>(g.place_slot_count, static_cast<std::uint32_t>(kMaxPlaceSlots));
  return g.place_slots[placed_[static_cast<std::size_t>(std::max(0, group))] % n];
}

GroupMask TaskController::eligible_groups() const noexcept {
  const GroupMask all = task_.group_count >= 32 ? ~GroupMask{0} : ((GroupMask{1} << task_.group_count) - 1);
  return all & ~resolved_;
}

bool TaskController::any_unresolved() const noexcept { return eligible_groups() != 0; }

bool TaskController::reached(const JointVector& target, std::initializer_list<Joint> joints) const noexcept {
  for (Joint j : joints) {
    if (std::fabs(commanded_[idx(j)] - target[idx(j)]) > kReachTolerance) return false;
  }
  return true;
}

void TaskController::apply_increment(const RpyIncrement& inc) noexcept {
  target_[idx(Joint::kYaw)] += inc.d_yaw_deg;
  target_[idx(Joint::kPitch)] += inc.d_pitch_deg;
  // Clamp the setpoint itself so it cannot wind up beyond a joint limit.
  target_ = arm_.clamp_to_limits(target_, commanded_);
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

void TaskController::finish_release(std::int64_t now_us, TickOutput& out) noexcept {
  if (carrying_ && active_group_ >= 0) {
    // Something was delivered from this station: it was not empty, look there again.
    grasp_retries_ = 0;
    empty_stations_ = 0;
    station_since_us_ = now_us;
    const auto g = static_cast<std::size_t>(active_group_);
    current_object_ = -1;  // delivered: not a give-up (its record still counts the attempt)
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
  if (!any_unresolved()) {
    enter(TaskState::kDone, now_us);
    has_target_ = false;
  } else if (advance) {
    station_exhausted(now_us, out);
  } else {
    enter_search(now_us);
  }
}

void TaskController::run_active(const TickInput& in, bool new_frame, TickOutput& out) noexcept {
  const std::int64_t now = in.now_us;

  // Dwell helper: true once `ok` has held for dwell_us.
  auto settled = [&](bool ok, std::int64_t dwell_us) {
    if (!ok) {
      phase_started_us_ = -1;
      return false;
    }
    if (phase_started_us_ < 0) phase_started_us_ = now;
    return now - phase_started_us_ >= dwell_us;
  };

  if (state_ == TaskState::kSearch) {
    const GantryTarget& st = station_target();
    target_[idx(Joint::kGantryX)] = st.x_m;
    target_[idx(Joint::kGantryY)] = st.y_m;
    target_[idx(Joint::kGantryZ)] = st.z_m;
    target_[idx(Joint::kPitch)] = fsm_.search_pitch_deg;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    // Settled once the gantry is there and the camera tilted back to the search pitch (after an
    // approach that corrected pitch, frames on the way show the wrong place too).
    if (station_ready_us_ < 0 &&
        settled(reached(target_, {Joint::kGantryX, Joint::kGantryY, Joint::kGantryZ, Joint::kPitch}), fsm_.settle_us)) {
      station_ready_us_ = now;
      sweep_start_us_ = now;
      phase_started_us_ = -1;
      if (station_since_us_ < 0) station_since_us_ = now;
    }
  }
  if (state_ == TaskState::kSearch && station_ready_us_ >= 0) out.flags |= kFlagStationReady;
  // Back in SEARCH without a delivery: the attempt at the object worked on has ended (before this
  // frame's selection, which must not keep that object as a candidate any more).
  if (state_ == TaskState::kSearch) end_attempt(out);
  // In SEARCH only frames captured at the station, after it settled, describe what is there.
  const bool frame_usable =
      state_ != TaskState::kSearch || (station_ready_us_ >= 0 && in.detections.capture_us >= station_ready_us_);

  std::optional<Selection> sel;
  if (new_frame) {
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
    if (is_seeking(state_) && frame_usable) {
      // Given-up objects are not candidates while looking for or centring on one (in APPROACH
      // the gantry has moved off the station height, and table points need the gantry at capture).
      const DetectionFrame* frame = &in.detections;
      DetectionFrame kept;
      if (fsm_.max_object_attempts > 0 && object_count_ > 0 && state_ != TaskState::kApproach) {
        out.ignored_observations = drop_given_up(in.detections, kept, current_object_);
        frame = &kept;
      }
      sel = selector_.select(*frame, eligible_groups());
      if (sel) {
        // A sighting alone does not make the station non-empty: a one-frame false positive would
        // restart the count for ever. confirm_target() does, once the arm has centred on it.
        has_target_ = true;
        target_obs_ = sel->target;
        if (sel->switched) out.flags |= kFlagTargetSwitched;
      } else {
        ++missed_frames_;
        has_target_ = false;
      }
    }
  }

  // Paper: the task ends when the host's similarity reaches τ_S. Only an S measured
  // after this task started counts, and never while an object is in the claw.
  if (is_seeking(state_) && in.has_similarity && std::isfinite(in.similarity) && in.similarity_us >= task_started_us_ &&
      in.similarity >= fsm_.tau_similarity) {
    out.flags |= kFlagTerminatedBySimilarity;
    enter(TaskState::kDone, now);
    has_target_ = false;
    return;
  }

  const int axis = idx(fsm_.approach_axis);
  const bool station_timed_out =
      fsm_.station_timeout_us > 0 && station_since_us_ >= 0 && now - station_since_us_ >= fsm_.station_timeout_us;

  if (state_ == TaskState::kSearch) {
    if (station_timed_out) {
      station_exhausted(now, out);
      return;
    }
    // The sweep starts (mid-range) once the gantry has settled at the station.
    target_[idx(Joint::kYaw)] = sweep_yaw_at(now);
    target_[idx(Joint::kPitch)] = fsm_.search_pitch_deg;
    target_[idx(Joint::kClaw)] = kClawOpen;
    if (new_frame && frame_usable) {
      if (sel) {
        // The box was measured from where the scan was when the frame was captured, one
        // detection latency ago: go back there, so ALIGN corrects from the pose it describes.
        enter(TaskState::kAlign, now);
        target_ = commanded_;
        if (in.detections.capture_us >= sweep_start_us_) {
          target_[idx(Joint::kYaw)] = sweep_yaw_at(in.detections.capture_us);
          target_ = arm_.clamp_to_limits(target_, commanded_);
        }  // else captured before this scan began (e.g. frozen in HOLD): the pose is unchanged
        controller_.reset();
        aligned_frames_ = 0;
        lost_frames_ = 0;
        open_loop_adjusted_ = false;
        if (fsm_.max_object_attempts > 0) current_object_ = find_object(sel->target, in.detections.capture_us);
        acquired_us_ = now;
      } else if (missed_frames_ >= fsm_.terminate_missed_frames) {
        station_exhausted(now, out);
        return;
      }
    }
    if (state_ == TaskState::kSearch) return;
  }

  if ((state_ == TaskState::kAlign || state_ == TaskState::kApproach) && fsm_.object_timeout_us > 0 &&
      acquired_us_ >= 0 && now - acquired_us_ >= fsm_.object_timeout_us) {
    // Not grasped in time (never centred, never close): give this object up from this station
    // (another may see or reach it better), look for others.
    give_up_current(/*from_this_station_only=*/true);
    enter_search(now);
    return;
  }

  if (state_ == TaskState::kAlign) {
    if (station_timed_out) {
      station_exhausted(now, out);
      return;
    }
    if (!new_frame) return;
    if (!sel) {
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
    lost_frames_ = 0;
    if (fsm_.open_loop) {
      if (!open_loop_adjusted_) {
        out.increment = controller_.one_shot(sel->target.box.cx, sel->target.box.cy);
        apply_increment_at(out.increment, in.detections.capture_us);
        open_loop_adjusted_ = true;
      }
      confirm_target();
      enter(TaskState::kApproach, now);
      return;
    }
    out.increment = controller_.update(sel->target.box.cx, sel->target.box.cy);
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
    return;
  }

  if (state_ == TaskState::kApproach) {
    if (phase_ == 1) {
      // Quarter turn under way: wait until yaw and gantry are there, then for a frame captured
      // after it (earlier frames show the old orientation and their pose history would pull
      // the arm back).
      if (settled(reached(target_, {Joint::kYaw, Joint::kGantryX, Joint::kGantryY}), fsm_.settle_us)) {
        phase_ = 2;
        phase_started_us_ = -1;
        turn_done_us_ = now;
        selector_.reset();  // the lock's remembered box is from before the turn
        controller_.reset();
      }
      return;
    }
    if (!new_frame) return;
    if (phase_ == 2) {
      if (in.detections.capture_us < turn_done_us_) return;
      phase_ = 3;
    }
    if (!sel) {
      if (++lost_frames_ >= fsm_.lost_frames) enter_search(now);
      return;
    }
    lost_frames_ = 0;
    if (!fsm_.open_loop) {
      out.increment = controller_.update(sel->target.box.cx, sel->target.box.cy);
      apply_increment_at(out.increment, in.detections.capture_us);
    }
    // Work-surface stop: the jaws' height from the commanded joints.
    const double floor_axis =
        fsm_.approach_floor_jaw_z_m + fsm_.jaw_reach_m * std::sin(commanded_[idx(Joint::kPitch)] * kDegToRad);
    const bool at_floor = fsm_.approach_floor_enabled && commanded_[axis] <= floor_axis + kReachTolerance;
    const bool close = is_close(sel->target.box, fsm_.tau_close) || at_floor;
    if (close && phase_ == 0 && fsm_.orient_aspect > 0.0 &&
        sel->target.box.w >= fsm_.orient_aspect * sel->target.box.h) {
      // The object lies along the jaws: turn yaw 90 deg about the jaw midpoint J. Seen from
      // above the jaws are r = jaw_reach * cos(pitch) ahead of the pivot G along
      // (-sin yaw, cos yaw) (+yaw turns left), so G' = J - r * (-sin yaw', cos yaw').
      const double yaw = commanded_[idx(Joint::kYaw)];
      const JointLimits& yl = arm_.limits(Joint::kYaw);
      const double turned = yaw + 90.0 <= yl.max && (yaw <= 0.0 || yaw - 90.0 < yl.min) ? yaw + 90.0 : yaw - 90.0;
      if (turned >= yl.min && turned <= yl.max) {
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
        return;
      }
    }
    if (close) {
      out.flags |= kFlagClose;
      active_group_ = sel->target.group;
      grasp_box_ = sel->target.box;
      enter(TaskState::kGrasp, now);
      return;
    }
    const JointLimits& l = arm_.limits(fsm_.approach_axis);
    double want = target_[axis] + fsm_.approach_step_per_frame;
    if (fsm_.approach_floor_enabled) want = std::max(want, floor_axis);  // never below the surface
    if (want < l.min || want > l.max) {
      // The axis is at its end of travel: grasp from as close as we can get.
      const double end = want < l.min ? l.min : l.max;
      target_[axis] = end;
      if (std::fabs(commanded_[axis] - end) <= kReachTolerance) {
        out.flags |= kFlagApproachExhausted;
        if (fsm_.grasp_when_exhausted) {
          active_group_ = sel->target.group;
          grasp_box_ = sel->target.box;
          enter(TaskState::kGrasp, now);
        } else {
          // Out of reach from here: raise (RELEASE with an open claw). With the object memory the
          // object is given up at this station and the sweep goes on here (others may be in
          // reach); without it, the next station (this one would find the same object again).
          carrying_ = false;
          if (fsm_.max_object_attempts > 0 && current_object_ >= 0) {
            give_up_current(/*from_this_station_only=*/true);
          } else {
            station_advance_pending_ = true;
          }
          enter(TaskState::kRelease, now);
        }
      }
    } else {
      target_[axis] = want;
    }
    return;
  }

  if (state_ == TaskState::kGrasp) {
    target_[idx(Joint::kClaw)] = kClawClosed;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    if (in.gripper == GripperState::kClosedEmpty) {
      grasp_missed(now, out);
    } else if (in.gripper == GripperState::kHolding) {
      carrying_ = true;
      enter(TaskState::kLift, now);
    } else if (now - state_entered_us_ >= fsm_.grasp_us && reached(target_, {Joint::kClaw})) {
      // Without gripper feedback: the claw is commanded shut and has had grasp_ms.
      carrying_ = true;
      enter(TaskState::kLift, now);
    }
    return;
  }

  if (state_ == TaskState::kLift) {
    target_[axis] = fsm_.lift_to;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    if (phase_ == 0) {
      if (!settled(reached(target_, {fsm_.approach_axis}), fsm_.settle_us)) return;
      if (fsm_.verify_frames <= 0 || in.gripper != GripperState::kUnknown) {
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
    if (verify_seen_ >= fsm_.verify_frames) {
      if (verify_group_seen_) {
        grasp_missed(now, out);  // the target is still in view, but not in the claw
      } else {
        // Nothing seen at all: cannot tell. In the sim runs this was a held object about as
        // often as a missed one, and opening the claw on a held one costs the object.
        enter(TaskState::kPlace, now);
      }
    }
    return;
  }

  if (state_ == TaskState::kPlace) {
    const GantryTarget& pt = place_target_for(active_group_);
    if (phase_ == 0) {
      // Travel at lift height first so the carried object clears the table.
      target_[idx(Joint::kGantryX)] = pt.x_m;
      target_[idx(Joint::kGantryY)] = pt.y_m;
      target_ = arm_.clamp_to_limits(target_, commanded_);
      if (settled(reached(target_, {Joint::kGantryX, Joint::kGantryY}), fsm_.settle_us)) {
        phase_ = 1;
        phase_started_us_ = -1;
      }
      return;
    }
    target_[idx(Joint::kGantryZ)] = pt.z_m;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    if (settled(reached(target_, {Joint::kGantryZ}), fsm_.settle_us)) enter(TaskState::kRelease, now);
    return;
  }

  if (state_ == TaskState::kRelease) {
    if (phase_ == 0) {
      target_[idx(Joint::kClaw)] = kClawOpen;
      target_ = arm_.clamp_to_limits(target_, commanded_);
      if (settled(reached(target_, {Joint::kClaw}), fsm_.release_us)) {
        phase_ = 1;
        phase_started_us_ = -1;
      }
      return;
    }
    target_[axis] = fsm_.lift_to;
    target_ = arm_.clamp_to_limits(target_, commanded_);
    if (settled(reached(target_, {fsm_.approach_axis}), fsm_.settle_us)) finish_release(now, out);
    return;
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
  if (fault_input_ && state_ != TaskState::kFault) {
    fault_ = in.fault;
    enter(TaskState::kFault, now);
    has_target_ = false;
    carrying_ = false;
    hold_safe_ = false;
    selector_.reset();
  }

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

  if (state_ == TaskState::kHold) {
    if (!stale && !link_down) {
      TaskState s = resume_state_;
      // After the safe pose the image no longer matches the aligned pose: look again.
      if (hold_safe_ && (s == TaskState::kAlign || s == TaskState::kApproach)) s = TaskState::kSearch;
      hold_safe_ = false;
      if (s == TaskState::kSearch) {
        enter_search(now);
      } else {
        enter(s, now);
      }
    } else if (now - state_entered_us_ >= fsm_.hold_timeout_us) {
      hold_safe_ = true;
      const double claw = commanded_[idx(Joint::kClaw)];
      target_ = arm_.safe_pose();
      if (fsm_.safe_pose_keeps_claw) target_[idx(Joint::kClaw)] = claw;
    }
  }

  if (is_active(state_)) run_active(in, new_frame, out);

  if (state_ == TaskState::kFault) {
    const double claw = commanded_[idx(Joint::kClaw)];
    target_ = arm_.safe_pose();
    if (fsm_.safe_pose_keeps_claw) target_[idx(Joint::kClaw)] = claw;
  } else if (state_ == TaskState::kDone) {
    target_ = arm_.home_pose();
  }

  bool slew_limited = false, joint_limited = false;
  commanded_ = arm_.slew_toward(commanded_, target_, slew_limited, joint_limited);
  if (station_ready_us_ >= 0 && !gantry_at_station()) station_ready_us_ = -1;  // it moved away
  history_[history_head_] = PoseSample{now, commanded_[idx(Joint::kYaw)], commanded_[idx(Joint::kPitch)]};
  history_head_ = (history_head_ + 1) % kPoseHistory;
  history_count_ = std::min(history_count_ + 1, kPoseHistory);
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
  out.station = station_;
  out.grasp_retries = static_cast<std::uint32_t>(grasp_retries_);
  out.objects_given_up = objects_given_up_;
  return out;
}

}  // namespace grasp::control
