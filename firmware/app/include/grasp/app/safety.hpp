#pragma once
// Safe start and stop: the arithmetic behind the start ramp and the shutdown budget, and the
// tracker that decides when the outputs may go off. No I/O, no clock: times are arguments.
//
// Start: the first commanded pose is the saved pose (pose_store.hpp), or, when the start pose is
// unknown, neutral_pose(): every actuator at its configured neutral_us (actuator value 0), clamped
// to the joint limits. ControlTick's StartRamp slews from there to home.
//
// Stop: the FSM slews every joint toward the safe pose at its own slew limit, so the move takes
// max_j ceil(|safe_j - q_j| / slew_j) ticks (shutdown_move_ticks). The budget is that move plus a
// margin; the worst case over the joint ranges (worst_shutdown_move_ticks) is what check-config
// holds against the unit's TimeoutStopSec (run.stop_timeout_ms).

#include <cstdint>

#include "grasp/control/arm.hpp"
#include "grasp/control/fsm_config.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/control/types.hpp"

namespace grasp::app {

// Every actuator at neutral_us (actuator value 0 solves M q = 0 with q = 0), clamped to the
// joint limits: where an unpowered hobby servo is assumed to be, and what it is sent first.
[[nodiscard]] control::JointVector neutral_pose(const control::ArmModel& arm) noexcept;

// The pose the shutdown drives to from `from`: the safe pose, with the claw left where it is
// when fsm.safe_pose_keeps_claw (a carried object is not dropped on the way).
[[nodiscard]] control::JointVector shutdown_target(const control::ArmModel& arm, const control::FsmConfig& fsm,
                                                   const control::JointVector& from) noexcept;

// Ticks the slew-limited move from `from` to shutdown_target(from) takes.
[[nodiscard]] std::int64_t shutdown_move_ticks(const control::ArmModel& arm, const control::FsmConfig& fsm,
                                               const control::JointVector& from) noexcept;

// The longest such move from anywhere inside the joint limits (each joint at the end of its range
// farther from its safe value; the claw only when the safe pose does not keep it).
[[nodiscard]] std::int64_t worst_shutdown_move_ticks(const control::ArmModel& arm,
                                                     const control::FsmConfig& fsm) noexcept;

// The budget for one shutdown: the move at the loop period, plus margin_us.
[[nodiscard]] std::int64_t shutdown_budget_us(std::int64_t move_ticks, std::int64_t period_us,
                                              std::int64_t margin_us) noexcept;

// Decides when the outputs may go off, from the loop's telemetry. Lifecycle: begin() when the
// loop has been told FaultCode::kShutdown, with the last commanded pose; then observe() with every
// newer TickOutput and the time (any monotonic clock, the one the budget is measured on) until it
// returns something other than kMoving.
class SafeStop {
 public:
  enum class Verdict : std::uint8_t { kMoving, kReached, kBudgetOut };

  SafeStop(const control::ArmModel& arm, const control::FsmConfig& fsm, std::int64_t period_us,
           std::int64_t margin_us) noexcept
      : arm_(arm), fsm_(fsm), period_us_(period_us), margin_us_(margin_us) {}

  void begin(const control::JointVector& from, std::int64_t now_us) noexcept;
  // Reached = the FSM reports that it commands the safe pose (kFlagSafePose) and every joint of
  // the commanded pose is at shutdown_target (the claw where it was held).
  Verdict observe(const control::TickOutput& out, std::int64_t now_us) noexcept;
  // Polling without a new output (the budget can still run out).
  Verdict poll(std::int64_t now_us) noexcept;

  [[nodiscard]] std::int64_t budget_us() const noexcept { return budget_us_; }
  [[nodiscard]] std::int64_t move_ticks() const noexcept { return move_ticks_; }
  [[nodiscard]] std::int64_t elapsed_us(std::int64_t now_us) const noexcept { return now_us - started_us_; }

 private:
  const control::ArmModel& arm_;
  const control::FsmConfig& fsm_;
  std::int64_t period_us_;
  std::int64_t margin_us_;
  control::JointVector target_ = control::JointVector::Zero();
  std::int64_t move_ticks_ = 0;
  std::int64_t budget_us_ = 0;
  std::int64_t started_us_ = 0;
  Verdict verdict_ = Verdict::kMoving;
};

}  // namespace grasp::app
