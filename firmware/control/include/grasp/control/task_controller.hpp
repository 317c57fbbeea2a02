#pragma once
// The task state machine and the one pure step function the RT loop calls:
//
//   TaskController ctl(cfg);                       // start-up (copies config)
//   ctl.start(task, now_us);                       // when a task arrives (RT-safe)
//   each tick: TickOutput out = ctl.step(in);      // RT-safe, no allocation, no clock
//             servo.write(out.pulses_us, out.actuator_count);
//
// Time is an input (TickInput::now_us); the controller never reads a clock. The
// controller steps once per *new* detection frame (capture_us newer than the last one
// processed), while the slew-limited joint command is advanced every tick, so the loop
// rate and the detection rate are independent.
//
// States and transitions (see README.md for the full table):
//   IDLE -start-> SEARCH -seen-> ALIGN -aligned-> APPROACH -close-> GRASP -> LIFT -> PLACE
//   -> RELEASE -> SEARCH (groups left) | DONE.
//   SEARCH/ALIGN/APPROACH -> DONE when S >= tau_S, or (SEARCH) when N frames without any
//   object of interest came at every search station in a row (N frames -> next station). Any active state -> HOLD in
//   the same tick when detections are older than stale_after or the link is down; HOLD -> safe pose after hold_timeout;
//   fresh data resumes. Any state -> FAULT on a fault input (safe pose); clear_fault -> IDLE.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "grasp/control/arm.hpp"
#include "grasp/control/controller.hpp"
#include "grasp/control/selection.hpp"
#include "grasp/control/table_point.hpp"
#include "grasp/control/types.hpp"

namespace grasp::control {

enum class TaskState : std::uint8_t {
  kIdle = 0,
  kSearch,
  kAlign,
  kApproach,
  kGrasp,
  kLift,
  kPlace,
  kRelease,
  kDone,
  kHold,
  kFault,
};
inline constexpr std::size_t kNumTaskStates = 11;
std::string_view to_string(TaskState s) noexcept;  // "IDLE", "SEARCH", ...

enum class FaultCode : std::uint8_t {
  kNone = 0,
  kServo,          // servo backend reported an error
  kCamera,         // effector camera failed
  kEmergencyStop,  // operator e-stop
  kShutdown,       // daemon shutting down: go to the safe pose
  kOther,
};
std::string_view to_string(FaultCode f) noexcept;

// What the gripper reports, if the backend can tell (most hobby servos cannot: kUnknown).
enum class GripperState : std::uint8_t { kUnknown = 0, kOpen, kHolding, kClosedEmpty };

inline constexpr std::size_t kMaxSearchStations = 8;

struct FsmConfig {
  std::int64_t stale_after_us = 1'000'000;   // detections older than this -> HOLD
  std::int64_t hold_timeout_us = 3'000'000;  // in HOLD this long -> safe pose
  double tau_similarity = 0.8;               // τ_S: S >= τ_S ends the task
  int terminate_missed_frames = 20;          // N: frames with no object of interest -> next station / DONE
  int lost_frames = 5;                       // ALIGN/APPROACH frames without target -> SEARCH
  int align_frames = 2;                      // consecutive centred frames to finish ALIGN
  // ALIGN is done when the target's raw image error |b - (0.5, 0.5)| is within this on both
  // axes (normalized image units). Separate from the controller's deadband so a loop without
  // a deadband (the paper's ablation) can still finish aligning under sensor noise.
  double align_tolerance = 0.02;
  bool open_loop = false;             // ablation: adjust once, then approach + grasp
  double tau_close = 0.2;             // τ_close on A(B) = w·h (normalized)
  std::int64_t grasp_us = 800'000;    // claw closing time when the gripper cannot report
  std::int64_t release_us = 600'000;  // claw opening time
  std::int64_t settle_us = 200'000;   // dwell after a gantry move reaches its target
  bool safe_pose_keeps_claw = true;   // do not drop a carried object when going safe
  // SEARCH scan: yaw sweeps a triangle wave over [yaw_min, yaw_max] at a fixed pitch,
  // with the gantry at the search position.
  double search_yaw_min_deg = -60.0;
  double search_yaw_max_deg = 60.0;
  std::int64_t search_period_us = 8'000'000;
  double search_pitch_deg = -30.0;
  GantryTarget search_position{0.30, 0.20, 0.35};
  // Multi-station search (extension): the claw reaches only a few cm around the gantry
  // pivot, so SEARCH sweeps at station i, and after terminate_missed_frames frames with no
  // object of interest moves the gantry to station i+1 (slew-limited, settle_us) and sweeps
  // again. Frames that see one do not count, but only an object the arm centred on (ALIGN ->
  // APPROACH) restarts the count: a flickering false positive cannot keep a station alive. The task ends (DONE) only
  // when every station came up empty in a row. Frames captured before the gantry settled at a station describe another
  // place and are ignored in SEARCH. Count 0 = the single station search_position.
  std::uint32_t search_station_count = 0;
  std::array<GantryTarget, kMaxSearchStations> search_stations{};
  // A station where something is seen but nothing gets delivered (out of reach, never
  // centred) is abandoned after this long, counted from when the gantry first settled there
  // (or from the last delivery), checked in SEARCH and ALIGN; it counts as empty. 0 = never.
  std::int64_t station_timeout_us = 0;
  // Missed-grasp detection without gripper feedback (extension): after LIFT, look at up to
  // verify_frames fresh frames. A held object moves with the eye-in-hand camera, so it stays
  // where its box was at GRASP, as large; a missed one stays on the table and shrinks or
  // moves in the image. Held: a target-group box centred within verify_radius of the GRASP
  // box with at least verify_area_ratio of its area. Missed: the target group is seen and no
  // box is held-like -> claw open, back to SEARCH, one retry. No detection at all for
  // verify_frames frames gives the benefit of the doubt (PLACE). verify_frames 0 = off.
  int verify_frames = 0;
  double verify_radius = 0.15;
  double verify_area_ratio = 0.5;
  // Consecutive missed grasps (vision or gripper feedback) tolerated at one station; one
  // more and the station is abandoned as if empty.
  int max_grasp_retries = 2;
  // Latency compensation (extension): a detection describes the frame captured capture_us
  // ago, so ALIGN/APPROACH apply the controller's increments to the pose the arm had at
  // capture time (from a pose history), not to the current setpoint; otherwise every
  // correction is applied again for each frame still in flight and the loop overshoots.
  // The target lock's match position is moved by the arm's own motion between captures,
  // using the effector camera's field of view.
  // APPROACH with the approach axis at its end of travel and the target still not "close":
  // true = grasp from there anyway (as close as it gets); false = the target is out of reach
  // from this station: raise and move on to the next station (the station counts as empty).
  bool grasp_when_exhausted = true;
  bool latency_compensation = true;
  // Object memory (extension): an object the arm cannot deliver (too thin, flat, out of reach,
  // never centred) stays on the table and is seen again at every sweep, so without a memory a
  // task never comes up empty and never ends. An object is identified by its group and where
  // its box centre lies on the table (table_point.hpp: the camera ray from the pose at capture
  // time, through the camera mount below, meets the plane z = table_z_m), within
  // object_match_m. An attempt at it begins when the arm has centred on it (ALIGN -> APPROACH).
  // After max_object_attempts attempts that did not deliver it, SEARCH and ALIGN ignore it for
  // the rest of the task, from every station. One found out of reach, or not grasped within
  // object_timeout, is ignored from that station only. 0 = no memory.
  int max_object_attempts = 3;
  double object_match_m = 0.04;
  double table_z_m = 0.0;
  // The effector camera on the claw (see table_point.hpp; fields of view below).
  double camera_forward_m = 0.09;
  double camera_up_m = 0.02;
  double camera_tilt_deg = 15.95;
  // An object not grasped within this long of its acquisition is given up at once (ALIGN that
  // never converges, APPROACH that never gets close). 0 = never.
  std::int64_t object_timeout_us = 0;
  double camera_hfov_deg = 62.2;  // PiCam v2
  double camera_vfov_deg = 48.8;
  // APPROACH advances `approach_axis` by `approach_step_per_frame` each new frame
  // (signed, in that joint's unit); LIFT moves it back to `lift_to`.
  Joint approach_axis = Joint::kGantryZ;
  double approach_step_per_frame = -0.01;
  double lift_to = 0.35;
  // Work-surface stop (extension; needs approach_axis = gantry z): "close" also when the jaw
  // midpoint has come down to approach_floor_jaw_z_m, its height computed from the joints as
  // gantry_z - jaw_reach_m * sin(pitch) (the jaws sit jaw_reach_m ahead of the wrist pivot
  // along the approach direction; +pitch tilts it down). The descent stops there. The box
  // area is a poor depth cue for long, flat or partly detected objects (a 13 cm marker fills
  // the frame 7 cm short of the jaws; the scissors' handles never do), while an object on a
  // table lies on a surface whose height the arm knows. Off by default (the paper's area rule).
  bool approach_floor_enabled = false;
  double approach_floor_jaw_z_m = 0.0;
  double jaw_reach_m = 0.16;
  // Quarter turn before closing (extension): roll is fixed, so the jaws close along the image's
  // x axis. When APPROACH is about to close and the target's box is at least orient_aspect times
  // wider than tall, the object lies along the jaws (the box cannot say which way it is tilted,
  // but a quarter turn puts it within 45 deg of across them either way): turn yaw by 90 deg
  // about the jaw midpoint (the gantry moves so the jaws stay over the object, using jaw_reach_m
  // and pitch), wait for a frame captured after the turn, then close. Once per approach.
  // 0 = off (the paper).
  double orient_aspect = 0.0;
};

inline constexpr std::size_t kMaxPlaceSlots = 8;

// One group of the task: where its objects go, and how many to place (0 = until no
// more are seen). With place_slot_count > 0 the n-th object of the group goes to
// place_slots[n % place_slot_count] (spread over the goal region, so objects are not dropped
// onto each other); otherwise every object goes to place_target.
struct GroupTask {
  GantryTarget place_target;
  std::uint16_t max_objects = 0;
  std::uint32_t place_slot_count = 0;
  std::array<GantryTarget, kMaxPlaceSlots> place_slots{};
};

struct Task {
  std::uint32_t group_count = 0;  // 1..kMaxGroups
  std::array<GroupTask, kMaxGroups> groups{};
};

struct TickInput {
  std::int64_t now_us = 0;      // loop clock (monotonic, µs)
  DetectionFrame detections;    // latest effector-camera detections (latest wins)
  bool link_up = false;         // host link alive (heartbeats)
  bool has_similarity = false;  // host's goal similarity S for the shelf view
  double similarity = 0.0;
  std::int64_t similarity_us = -1;             // when S was measured (loop clock)
  bool has_feedback = false;                   // servo position feedback, if the backend has it;
  JointVector feedback = JointVector::Zero();  // used to seed the first command
  GripperState gripper = GripperState::kUnknown;
  FaultCode fault = FaultCode::kNone;  // anything but kNone forces FAULT
};

// Bit flags in TickOutput::flags.
enum TickFlag : std::uint32_t {
  kFlagNewFrame = 1u << 0,  // a new detection frame was processed
  kFlagStale = 1u << 1,     // detections older than stale_after (or none)
  kFlagLinkDown = 1u << 2,
  kFlagSafePose = 1u << 3,             // commanding the safe pose
  kFlagClose = 1u << 4,                // A(target) >= tau_close
  kFlagSlewLimited = 1u << 5,          // some joint's step was cut by the slew limit
  kFlagJointLimited = 1u << 6,         // some target was clamped to a joint limit
  kFlagRejectedObservation = 1u << 7,  // an invalid (NaN/out-of-image/bad group) observation was ignored
  kFlagTargetSwitched = 1u << 8,
  kFlagTerminatedBySimilarity = 1u << 9,
  kFlagTerminatedByMissedFrames = 1u << 10,
  kFlagApproachExhausted = 1u << 11,  // approach axis hit its limit before "close"
  kFlagGraspMissed = 1u << 12,        // gripper closed on nothing
  kFlagLocked = 1u << 13,             // the selector holds a target lock
  kFlagStationChanged = 1u << 14,     // SEARCH moved on to the next search station
  kFlagGraspVerified = 1u << 15,      // after LIFT the camera saw the object in the claw
  kFlagStationReady = 1u << 16,       // SEARCH: the gantry has settled at the station
  kFlagObjectGivenUp = 1u << 17,      // an object was given up this tick (object memory)
  kFlagQuarterTurn = 1u << 18,        // APPROACH: a wide box started a 90 deg turn about the jaws
};

struct TickOutput {
  JointVector joints = JointVector::Zero();  // commanded, always within limits and slew
  PulseArray pulses_us{};                    // joints mixed to actuator pulses, clamped
  std::uint32_t actuator_count = 0;
  TaskState state = TaskState::kIdle;
  TaskState resume_state = TaskState::kIdle;  // what HOLD will resume
  FaultCode fault = FaultCode::kNone;
  bool has_target = false;
  Observation target{};      // valid when has_target
  RpyIncrement increment{};  // last controller step (this tick, if any)
  std::uint32_t flags = 0;
  std::uint32_t missed_frames = 0;         // consecutive frames without an object of interest
  std::uint32_t placed_total = 0;          // objects released at a place target this task
  std::uint32_t station = 0;               // current search station index
  std::uint32_t grasp_retries = 0;         // consecutive missed grasps at this station
  std::uint32_t objects_given_up = 0;      // objects given up this task (object memory)
  std::uint32_t ignored_observations = 0;  // this frame's boxes of given-up objects
  [[nodiscard]] bool has(TickFlag f) const noexcept { return (flags & f) != 0; }
};

// The camera model of the object memory, from the config (mount and fields of view), and the
// view from a commanded pose (gantry, yaw, pitch; the controller's axis signs).
CameraMount camera_mount(const FsmConfig& f) noexcept;
ArmView arm_view(const JointVector& q, const ControllerConfig& c) noexcept;

struct ControlConfig;  // config.hpp

class TaskController {
 public:
  explicit TaskController(const ControlConfig& cfg);

  // RT-safe. Begin `task` (from IDLE or DONE, or replacing a running task). Refused
  // (false) in FAULT, when group_count is 0 or > kMaxGroups, or when a place target is
  // non-finite. Place targets outside the gantry's limits are clamped to them.
  bool start(const Task& task, std::int64_t now_us) noexcept;

  // RT-safe. Abandon the task: IDLE, command the home pose. No effect in FAULT.
  void stop() noexcept;

  // RT-safe. Leave FAULT for IDLE. Refused (false) if not in FAULT or if the last
  // tick still reported a fault.
  bool clear_fault() noexcept;

  // RT-safe. One tick: read the inputs, run the FSM, produce the command.
  TickOutput step(const TickInput& in) noexcept;

  [[nodiscard]] TaskState state() const noexcept { return state_; }
  [[nodiscard]] const ArmModel& arm() const noexcept { return arm_; }
  [[nodiscard]] const FsmConfig& fsm_config() const noexcept { return fsm_; }
  [[nodiscard]] const JointVector& commanded() const noexcept { return commanded_; }

 private:
  void enter(TaskState s, std::int64_t now_us) noexcept;
  void enter_search(std::int64_t now_us) noexcept;
  bool any_unresolved() const noexcept;
  GroupMask eligible_groups() const noexcept;
  bool reached(const JointVector& target, std::initializer_list<Joint> joints) const noexcept;
  void apply_increment(const RpyIncrement& inc) noexcept;
  void run_active(const TickInput& in, bool new_frame, TickOutput& out) noexcept;
  void finish_release(std::int64_t now_us, TickOutput& out) noexcept;
  // The SEARCH scan's yaw at loop time t_us (a pure function of time since the station settled).
  [[nodiscard]] double sweep_yaw_at(std::int64_t t_us) const noexcept;
  [[nodiscard]] bool gantry_at_station() const noexcept;  // commanded gantry == station target
  struct PoseSample {
    std::int64_t t_us = 0;
    double yaw_deg = 0.0;
    double pitch_deg = 0.0;
  };
  // The commanded yaw/pitch at loop time t_us (the newest sample not after it; the oldest
  // kept one if t_us is older than the history).
  [[nodiscard]] PoseSample pose_at(std::int64_t t_us) const noexcept;
  // Apply a controller increment measured on the frame captured at capture_us.
  void apply_increment_at(const RpyIncrement& inc, std::int64_t capture_us) noexcept;
  [[nodiscard]] std::uint32_t station_count() const noexcept;
  [[nodiscard]] const GantryTarget& station_target() const noexcept;
  // The current station came up empty (or was abandoned): next station, or DONE when every
  // station in a row was. Returns true when the task ended.
  bool station_exhausted(std::int64_t now_us, TickOutput& out) noexcept;
  void grasp_missed(std::int64_t now_us, TickOutput& out) noexcept;
  // Object memory: where `box`, seen in the frame captured at capture_us, lies on the table
  // (nullopt: the ray misses the table; such a sighting cannot be remembered).
  [[nodiscard]] std::optional<Eigen::Vector2d> table_point_of(const Box& box, std::int64_t capture_us) const noexcept;
  // Copies `in` without the boxes of given-up objects at this station (all but `keep`, the
  // object being worked on); returns how many were dropped.
  std::uint32_t drop_given_up(const DetectionFrame& in, DetectionFrame& out, int keep) const noexcept;
  // The record of the object `o` seen at capture_us (a new one if none matches): its index, or
  // -1 if it cannot be placed on the table.
  int find_object(const Observation& o, std::int64_t capture_us) noexcept;
  // ALIGN -> APPROACH: the station is not empty, and an attempt at current_object_ begins.
  void confirm_target() noexcept;
  // The object being worked on gets no more attempts: anywhere, or only from this station
  // (out of reach, or not grasped within object_timeout: another station may do better).
  void give_up_current(bool from_this_station_only) noexcept;
  // The attempt at current_object_ ended without a delivery (SEARCH again): report a give-up.
  void end_attempt(TickOutput& out) noexcept;
  [[nodiscard]] const GantryTarget& place_target_for(int group) const noexcept;

  FsmConfig fsm_;
  ArmModel arm_;
  RpyController controller_;
  TargetSelector selector_;

  TaskState state_ = TaskState::kIdle;
  TaskState resume_state_ = TaskState::kIdle;
  FaultCode fault_ = FaultCode::kNone;
  bool fault_input_ = false;
  std::int64_t state_entered_us_ = 0;
  std::int64_t task_started_us_ = 0;
  std::int64_t last_frame_us_ = -1;
  std::int64_t phase_started_us_ = -1;  // dwell timer inside a state (-1 = not started)
  int phase_ = 0;                       // sub-step inside PLACE / RELEASE
  bool initialized_ = false;
  bool hold_safe_ = false;
  bool carrying_ = false;
  bool open_loop_adjusted_ = false;
  int missed_frames_ = 0;
  int aligned_frames_ = 0;
  int lost_frames_ = 0;
  std::uint32_t station_ = 0;
  std::uint32_t empty_stations_ = 0;    // stations in a row that came up empty
  std::int64_t station_ready_us_ = -1;  // gantry settled at station_ since (-1: not there)
  std::int64_t sweep_start_us_ = 0;     // time base of the SEARCH scan
  std::int64_t station_since_us_ = -1;  // when the gantry first settled at station_ (-1: not yet)
  int grasp_retries_ = 0;
  int verify_seen_ = 0;                   // frames examined after LIFT
  bool verify_group_seen_ = false;        // the target group was seen in one of them
  std::int64_t verify_after_us_ = -1;     // only frames captured after this count
  bool station_advance_pending_ = false;  // abandon the station once the claw is open again
  Box grasp_box_{};                       // the target's box when GRASP began
  struct ObjectRecord {
    std::uint8_t group = 0;
    Eigen::Vector2d at_m = Eigen::Vector2d::Zero();  // on the table
    int attempts = 0;                                // anywhere: missed grasps and lost approaches
    std::uint32_t unreachable_from = 0;              // bit i: given up from station i
  };
  [[nodiscard]] bool given_up_here(const ObjectRecord& r) const noexcept;
  static constexpr std::size_t kMaxObjectRecords = 32;
  std::array<ObjectRecord, kMaxObjectRecords> objects_{};
  std::size_t object_count_ = 0;
  std::size_t object_next_ = 0;    // ring position to overwrite when the table is full
  int current_object_ = -1;        // record of the object being worked on (-1: none)
  std::int64_t acquired_us_ = -1;  // when current_object_ was acquired
  std::uint32_t objects_given_up_ = 0;
  std::int64_t turn_done_us_ = -1;  // APPROACH: the quarter turn finished (phase_ 2/3)
  // Commanded yaw/pitch per tick, newest at history_head_ - 1: 1024 ticks = 20 s at 50 Hz.
  static constexpr std::size_t kPoseHistory = 1024;
  std::array<PoseSample, kPoseHistory> history_{};
  std::size_t history_head_ = 0;
  std::size_t history_count_ = 0;
  std::uint32_t placed_total_ = 0;
  int active_group_ = -1;
  Task task_{};
  std::array<std::uint16_t, kMaxGroups> placed_{};
  GroupMask resolved_ = 0;
  JointVector commanded_ = JointVector::Zero();
  JointVector target_ = JointVector::Zero();
  bool has_target_ = false;
  Observation target_obs_{};
  RpyIncrement last_increment_{};
};

}  // namespace grasp::control
