#include "grasp/app/safety.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::app {

using control::Joint;
using control::JointVector;
using control::kNumJoints;

JointVector neutral_pose(const control::ArmModel& arm) noexcept {
  return arm.clamp_to_limits(JointVector::Zero(), arm.home_pose());
}

JointVector shutdown_target(const control::ArmModel& arm, const control::FsmConfig& fsm,
                            const JointVector& from) noexcept {
  JointVector t = arm.safe_pose();
  if (fsm.safe_pose_keeps_claw) t[control::idx(Joint::kClaw)] = from[control::idx(Joint::kClaw)];
  return t;
}

namespace {

std::int64_t ticks_for(double distance, double slew_per_tick) noexcept {
  if (!(distance > 0.0) || !(slew_per_tick > 0.0)) return 0;
  // The limiter moves exactly slew_per_tick per tick until the remainder is smaller.
  return static_cast<std::int64_t>(std::ceil(distance / slew_per_tick - 1e-9));
}

}  // namespace

std::int64_t shutdown_move_ticks(const control::ArmModel& arm, const control::FsmConfig& fsm,
                                 const JointVector& from) noexcept {
  const JointVector q = arm.clamp_to_limits(from, arm.home_pose());
  const JointVector target = shutdown_target(arm, fsm, q);
  std::int64_t ticks = 0;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const auto i = static_cast<int>(j);
    ticks = std::max(ticks, ticks_for(std::abs(target[i] - q[i]), arm.limits(static_cast<Joint>(j)).slew_per_tick));
  }
  return ticks;
}

std::int64_t worst_shutdown_move_ticks(const control::ArmModel& arm, const control::FsmConfig& fsm) noexcept {
  const JointVector safe = arm.safe_pose();
  std::int64_t ticks = 0;
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const auto joint = static_cast<Joint>(j);
    if (joint == Joint::kClaw && fsm.safe_pose_keeps_claw) continue;
    const auto& l = arm.limits(joint);
    const double s = safe[static_cast<int>(j)];
    ticks = std::max(ticks, ticks_for(std::max(s - l.min, l.max - s), l.slew_per_tick));
  }
  return ticks;
}

std::int64_t shutdown_budget_us(std::int64_t move_ticks, std::int64_t period_us, std::int64_t margin_us) noexcept {
  return move_ticks * period_us + margin_us;
}

void SafeStop::begin(const JointVector& from, std::int64_t now_us) noexcept {
  target_ = shutdown_target(arm_, fsm_, arm_.clamp_to_limits(from, arm_.home_pose()));
  move_ticks_ = shutdown_move_ticks(arm_, fsm_, from);
  budget_us_ = shutdown_budget_us(move_ticks_, period_us_, margin_us_);
  started_us_ = now_us;
  verdict_ = Verdict::kMoving;
}

SafeStop::Verdict SafeStop::observe(const control::TickOutput& out, std::int64_t now_us) noexcept {
  if (verdict_ != Verdict::kMoving) return verdict_;
  if (out.has(control::kFlagSafePose)) {
    // The claw is compared with what the FSM holds now (it may have closed before the fault).
    JointVector t = target_;
    if (fsm_.safe_pose_keeps_claw) t[control::idx(Joint::kClaw)] = out.joints[control::idx(Joint::kClaw)];
    if ((out.joints - t).cwiseAbs().maxCoeff() < 1e-9) verdict_ = Verdict::kReached;
  }
  return poll(now_us);
}

SafeStop::Verdict SafeStop::poll(std::int64_t now_us) noexcept {
  if (verdict_ == Verdict::kMoving && now_us - started_us_ >= budget_us_) verdict_ = Verdict::kBudgetOut;
  return verdict_;
}

}  // namespace grasp::app
