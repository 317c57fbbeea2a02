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
//
// Where it lives: task_controller.cpp (lifecycle, step, HOLD/FAULT, the dispatch to one handler
// per active state and the steps they share), task_states_seek.cpp (on_search, on_align,
// on_approach), task_states_carry.cpp (on_grasp, on_lift, on_place, on_release). Which objects
// were seen where and which are given up is ObjectMemory (object_memory.hpp); the stations and
// the yaw sweep are SearchPattern (search_pattern.hpp); the parameters are FsmConfig
// (fsm_config.hpp).

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string_view>

#include "grasp/control/arm.hpp"
#include "grasp/control/controller.hpp"
#include "grasp/control/fsm_config.hpp"
#include "grasp/control/object_memory.hpp"
#include "grasp/control/search_pattern.hpp"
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
  kFlagTaskSwitched = 1u << 19,       // a task that waited for the carry to finish began this tick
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

struct ControlConfig;  // config.hpp

class TaskController {
 public:
  explicit TaskController(const ControlConfig& cfg);

  // RT-safe. Begin `task` (from IDLE or DONE, or replacing a running task). Refused
  // (false) in FAULT, when group_count is 0 or > kMaxGroups, or when a place target is
  // non-finite. Place targets outside the gantry's limits are clamped to them.
  // Task switch: while an object is in the claw (GRASP to RELEASE, also in HOLD) the task is
  // accepted but waits: the object is first placed at the running task's place target, and
  // the new task begins once the claw is open and raised again (kFlagTaskSwitched); the
  // camera check after LIFT is skipped meanwhile. A later start() replaces the waiting task;
  // stop() and FAULT drop it. switch_pending() tells.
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
  // A task given to start() waits for the carried object to be placed.
  [[nodiscard]] bool switch_pending() const noexcept { return switch_pending_; }

 private:
  // The commanded yaw/pitch at one tick (the pose history, for latency compensation and the
  // object memory's view at a frame's capture time).
  struct PoseSample {
    std::int64_t t_us = 0;
    double yaw_deg = 0.0;
    double pitch_deg = 0.0;
  };
  // What this tick's detections give the active state's handler.
  struct Sighting {
    bool new_frame = false;        // a new frame, not stale
    bool usable = false;           // in SEARCH: captured at the station after it settled; else true
    std::optional<Selection> sel;  // the target in it (seeking states only)
  };

  // Lifecycle and the tick (task_controller.cpp).
  static bool is_valid_task(const Task& task) noexcept;
  // An object is in the claw, or the claw is closing on one (GRASP), HOLD included.
  [[nodiscard]] bool holds_object() const noexcept;
  void begin_task(const Task& task, std::int64_t now_us) noexcept;
  void enter(TaskState s, std::int64_t now_us) noexcept;
  void enter_search(std::int64_t now_us) noexcept;
  void enter_done(std::int64_t now_us) noexcept;
  void latch_fault(FaultCode f, std::int64_t now_us) noexcept;
  void run_hold(bool fresh, std::int64_t now_us) noexcept;
  void command_safe_pose() noexcept;
  void finish_tick(std::int64_t now_us, bool slew_limited, bool joint_limited, TickOutput& out) noexcept;
  // One tick of SEARCH..RELEASE: the shared prologue, then the state's handler.
  void run_active(const TickInput& in, bool new_frame, TickOutput& out) noexcept;
  // A new frame: the lock follows the arm's own motion, invalid observations are flagged, and in
  // the seeking states the target is selected (without given-up objects).
  Sighting observe(const TickInput& in, bool new_frame, TickOutput& out) noexcept;
  // The paper's end of a task: S >= tau_S, measured after start(), while not carrying.
  bool ends_by_similarity(const TickInput& in, TickOutput& out) noexcept;

  // Shared steps (task_controller.cpp).
  // Dwell inside a state: true once `ok` has held for dwell_us (phase_started_us_ is the clock).
  bool settled(bool ok, std::int64_t dwell_us, std::int64_t now_us) noexcept;
  [[nodiscard]] bool reached(const JointVector& target, std::initializer_list<Joint> joints) const noexcept;
  [[nodiscard]] bool gantry_at_station() const noexcept;  // commanded gantry == station target
  [[nodiscard]] GroupMask eligible_groups() const noexcept;
  [[nodiscard]] bool any_unresolved() const noexcept;
  void apply_increment(const RpyIncrement& inc) noexcept;
  // Apply a controller increment measured on the frame captured at capture_us.
  void apply_increment_at(const RpyIncrement& inc, std::int64_t capture_us) noexcept;
  void record_pose(std::int64_t now_us) noexcept;
  // The commanded yaw/pitch at loop time t_us (the newest sample not after it; the oldest
  // kept one if t_us is older than the history).
  [[nodiscard]] PoseSample pose_at(std::int64_t t_us) const noexcept;
  // The camera's view for the frame captured at capture_us. SEARCH and ALIGN keep the gantry at
  // the station, so its commanded position is the one at capture; yaw and pitch come from the
  // pose history.
  [[nodiscard]] ArmView view_at(std::int64_t capture_us) const noexcept;

  // Seeking: SEARCH, ALIGN, APPROACH (task_states_seek.cpp).
  void reach_station(std::int64_t now_us, TickOutput& out) noexcept;
  void on_search(const TickInput& in, const Sighting& seen, TickOutput& out) noexcept;
  void acquire(const TickInput& in, const Selection& sel) noexcept;  // SEARCH -> ALIGN
  void on_align(const TickInput& in, const Sighting& seen, TickOutput& out) noexcept;
  void on_approach(const TickInput& in, const Sighting& seen, TickOutput& out) noexcept;
  // APPROACH about to close on a box along the jaws: turn yaw 90 deg about the jaw midpoint.
  // Returns false (close as it is) when yaw has no room either way.
  bool start_quarter_turn(TickOutput& out) noexcept;
  void step_approach_axis(const Selection& sel, double floor_axis, std::int64_t now_us, TickOutput& out) noexcept;
  // ALIGN/APPROACH: not grasped within object_timeout of the acquisition; gives the object up
  // from this station and goes back to SEARCH. Returns true when it did.
  bool object_timed_out(std::int64_t now_us) noexcept;
  // ALIGN -> APPROACH: the station is not empty, and an attempt at the object begins.
  void confirm_target() noexcept;
  // The current station came up empty (or was abandoned): next station, or DONE when every
  // station in a row was. Returns true when the task ended.
  bool station_exhausted(std::int64_t now_us, TickOutput& out) noexcept;

  // Carrying: GRASP, LIFT, PLACE, RELEASE (task_states_carry.cpp).
  void begin_grasp(const Selection& sel, std::int64_t now_us) noexcept;  // APPROACH -> GRASP
  void on_grasp(const TickInput& in, TickOutput& out) noexcept;
  void on_lift(const TickInput& in, bool new_frame, TickOutput& out) noexcept;
  // LIFT's look at one frame after the lift: held, missed, or not decided yet.
  void verify_grasp(const TickInput& in, TickOutput& out) noexcept;
  void on_place(std::int64_t now_us) noexcept;
  void on_release(std::int64_t now_us, TickOutput& out) noexcept;
  void finish_release(std::int64_t now_us, TickOutput& out) noexcept;
  void grasp_missed(std::int64_t now_us, TickOutput& out) noexcept;
  [[nodiscard]] const GantryTarget& place_target_for(int group) const noexcept;

  FsmConfig fsm_;
  ArmModel arm_;
  RpyController controller_;
  TargetSelector selector_;
  SearchPattern search_;
  ObjectMemory memory_;

  TaskState state_ = TaskState::kIdle;
  TaskState resume_state_ = TaskState::kIdle;
  FaultCode fault_ = FaultCode::kNone;
  bool fault_input_ = false;
  std::int64_t state_entered_us_ = 0;
  std::int64_t task_started_us_ = 0;
  std::int64_t last_frame_us_ = -1;
  std::int64_t phase_started_us_ = -1;  // dwell timer inside a state (-1 = not started)
  int phase_ = 0;                       // sub-step inside APPROACH / LIFT / PLACE / RELEASE
  bool initialized_ = false;
  bool hold_safe_ = false;
  bool carrying_ = false;
  bool open_loop_adjusted_ = false;
  int missed_frames_ = 0;
  int aligned_frames_ = 0;
  int lost_frames_ = 0;
  int grasp_retries_ = 0;
  int verify_seen_ = 0;                   // frames examined after LIFT
  bool verify_group_seen_ = false;        // the target group was seen in one of them
  std::int64_t verify_after_us_ = -1;     // only frames captured after this count
  bool station_advance_pending_ = false;  // abandon the station once the claw is open again
  Box grasp_box_{};                       // the target's box when GRASP began
  std::int64_t acquired_us_ = -1;         // when the object worked on was acquired
  std::int64_t turn_done_us_ = -1;        // APPROACH: the quarter turn finished (phase_ 2/3)
  // Commanded yaw/pitch per tick, newest at history_head_ - 1: 1024 ticks = 20 s at 50 Hz.
  static constexpr std::size_t kPoseHistory = 1024;
  std::array<PoseSample, kPoseHistory> history_{};
  std::size_t history_head_ = 0;
  std::size_t history_count_ = 0;
  std::uint32_t placed_total_ = 0;
  int active_group_ = -1;
  Task task_{};
  Task pending_task_{};  // start() while holding an object: begins after its release
  bool switch_pending_ = false;
  std::array<std::uint16_t, kMaxGroups> placed_{};
  GroupMask resolved_ = 0;
  JointVector commanded_ = JointVector::Zero();
  JointVector target_ = JointVector::Zero();
  bool has_target_ = false;
  Observation target_obs_{};
};

}  // namespace grasp::control
