// Safe start and stop through the sim backend (the servo twin) on an injected clock: the start
// ramp from a saved pose and from an unknown one, and the shutdown from the worst-case pose.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>

#include "grasp/app/control_tick.hpp"
#include "grasp/app/daemon.hpp"
#include "grasp/app/rt_loop.hpp"
#include "grasp/app/safety.hpp"
#include "grasp/control/config.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/sim_hal.hpp"
#include "grasp/sim/world.hpp"

using namespace grasp::app;
namespace control = grasp::control;
namespace hal = grasp::hal;
namespace sim = grasp::sim;
using control::Joint;
using control::JointVector;

namespace {

constexpr double kEps = 1e-9;

// The daemon's sim backend on a ManualClock: each tick's sleep steps the world to the deadline.
struct SimRig {
  explicit SimRig(const StartRamp& ramp) {
    auto scenario = sim::sorting_scenario(1);
    EXPECT_TRUE(scenario.ok());
    auto w = sim::World::create(sim::WorldConfig{}, *scenario);
    EXPECT_TRUE(w.ok()) << w.error().describe();
    world = std::make_shared<sim::SimWorld>(std::move(*w));
    servo = std::make_unique<sim::SimServoOutput>(world);
    EXPECT_TRUE(servo->start().ok());
    clock.set_on_sleep([this](std::int64_t, std::int64_t to_us) { world->step_to(to_us); });
    auto t = ControlTick::create(ctl, *servo, io, ramp);
    EXPECT_TRUE(t.ok()) << t.error().describe();
    tick = std::move(*t);
  }
  // One loop tick; returns the commanded pose.
  const JointVector& step() {
    loop.run(*tick, stop, 1);
    EXPECT_EQ(tick->servo_errors(), 0u);
    return tick->last_output().joints;
  }

  control::ControlConfig cfg;
  control::TaskController ctl{cfg};
  std::shared_ptr<sim::SimWorld> world;
  std::unique_ptr<sim::SimServoOutput> servo;
  hal::ManualClock clock{0};
  RtLoop loop{clock, LoopConfig{}};
  ControlIo io;
  std::unique_ptr<ControlTick> tick;
  std::atomic<bool> stop{false};
};

// Largest |step| / slew_per_tick over the joints between two commanded poses.
double slew_ratio(const control::ArmModel& arm, const JointVector& a, const JointVector& b) {
  double r = 0.0;
  for (std::size_t j = 0; j < control::kNumJoints; ++j) {
    const auto i = static_cast<int>(j);
    r = std::max(r, std::abs(b[i] - a[i]) / arm.limits(static_cast<Joint>(j)).slew_per_tick);
  }
  return r;
}

// Each joint at the end of its range farther from its safe value, the claw closed (carrying).
JointVector worst_case_pose(const control::ArmModel& arm) {
  JointVector q = arm.safe_pose();
  for (std::size_t j = 0; j < control::kNumJoints; ++j) {
    const auto& l = arm.limits(static_cast<Joint>(j));
    const double s = q[static_cast<int>(j)];
    q[static_cast<int>(j)] = (s - l.min) >= (l.max - s) ? l.min : l.max;
  }
  q[control::idx(Joint::kClaw)] = 1.0;
  return q;
}

void publish_start(ControlIo& io) {
  TaskCommand& cmd = io.commands.back();
  cmd.seq = 1;
  cmd.kind = TaskCommand::Kind::kStart;
  cmd.task.group_count = 1;
  io.commands.publish();
}

// Runs the ramp to its end: every tick within `fraction` of the slew limits, the first tick at
// `from`, the last at home. Returns the number of ticks.
int run_ramp(SimRig& r, const JointVector& from, double fraction) {
  const control::ArmModel& arm = r.ctl.arm();
  constexpr int kClaw = control::idx(Joint::kClaw);
  JointVector prev = r.step();
  EXPECT_LT((prev - from).cwiseAbs().maxCoeff(), kEps) << "the first tick commands the start pose itself";
  int ticks = 1;
  while (r.tick->ramping() && ticks < 100'000) {
    const JointVector q = r.step();
    EXPECT_LE(slew_ratio(arm, prev, q), fraction + kEps) << "tick " << ticks;
    JointVector rest = prev - arm.home_pose();
    rest[kClaw] = 0.0;
    if (rest.cwiseAbs().maxCoeff() > 0.0) EXPECT_EQ(q[kClaw], from[kClaw]) << "the claw moves last, tick " << ticks;
    prev = q;
    ++ticks;
  }
  EXPECT_LT((prev - arm.home_pose()).cwiseAbs().maxCoeff(), kEps);
  return ticks;
}

}  // namespace

TEST(SafeStart, FromASavedPoseNoJointOutrunsItsSlewLimitAndTheControllerTakesOverAtHome) {
  control::ControlConfig cfg;
  const control::ArmModel arm(cfg.arm);
  StartRamp ramp;
  ramp.enabled = true;
  ramp.from = worst_case_pose(arm);
  SimRig r(ramp);
  publish_start(r.io);  // a task sent during the ramp waits for its end
  const int ticks = run_ramp(r, ramp.from, 1.0);
  // y from its far end to home is the longest joint move: 0.5 m at 2 mm per tick, after the
  // first tick at the start pose (each last step may be a rounding remainder); then the claw,
  // closed in the saved pose, opens: 20 ticks.
  EXPECT_NEAR(ticks, 1 + 250 + 20, 2);
  EXPECT_EQ(r.ctl.state(), control::TaskState::kIdle);
  JointVector prev = r.tick->last_output().joints;
  for (int i = 0; i < 200; ++i) {  // then the task runs, still within the slew limits
    const JointVector q = r.step();
    EXPECT_LE(slew_ratio(arm, prev, q), 1.0 + kEps) << "tick " << i << " after the ramp";
    prev = q;
  }
  EXPECT_NE(r.ctl.state(), control::TaskState::kIdle);
}

TEST(SafeStart, FromAnUnknownPoseTheRampStartsAtNeutralAtTheSlowRate) {
  control::ControlConfig cfg;
  const control::ArmModel arm(cfg.arm);
  StartRamp ramp;
  ramp.enabled = true;
  ramp.from = neutral_pose(arm);
  ramp.rate_fraction = RunSection{}.start_unknown_slew_fraction;
  SimRig r(ramp);
  // Neutral is every actuator at its neutral_us.
  const auto pulses = arm.joints_to_pulses_us(ramp.from);
  for (std::uint32_t i = 0; i < arm.actuator_count(); ++i)
    EXPECT_NEAR(pulses[i], cfg.arm.actuators[i].neutral_us, 1e-6) << "actuator " << i;
  const int ticks = run_ramp(r, ramp.from, ramp.rate_fraction);
  EXPECT_NEAR(ticks, 1 + 800, 1);  // z 0 -> 0.4 m at a quarter of 2 mm per tick
}

TEST(SafeStart, WithoutARampTheControllerStartsAtHomeAsBefore) {
  SimRig r(StartRamp{});
  EXPECT_FALSE(r.tick->ramping());
  EXPECT_LT((r.step() - r.ctl.arm().home_pose()).cwiseAbs().maxCoeff(), kEps);
}

TEST(SafeStop, FromTheWorstCasePoseTheSafePoseIsReachedBeforeTheOutputsGoOff) {
  control::ControlConfig cfg;
  const control::ArmModel arm(cfg.arm);
  StartRamp ramp;
  ramp.enabled = true;
  ramp.from = worst_case_pose(arm);  // a restart left the arm at its lowest, carrying
  SimRig r(ramp);
  r.io.external_fault.store(static_cast<std::uint8_t>(control::FaultCode::kShutdown));  // SIGTERM at once

  const RunSection run;
  SafeStop stop(arm, cfg.fsm, r.loop.period_us(), run.shutdown_margin_ms * 1000);
  stop.begin(ramp.from, r.clock.now_us());
  EXPECT_EQ(stop.move_ticks(), 300);  // z: 0 -> 0.6 m at 2 mm per tick, 6 s at 50 Hz
  EXPECT_EQ(stop.budget_us(), 300 * 20'000 + 1'000'000);
  EXPECT_EQ(stop.move_ticks(), worst_shutdown_move_ticks(arm, cfg.fsm));

  SafeStop::Verdict v = SafeStop::Verdict::kMoving;
  JointVector prev = ramp.from;
  int ticks = 0;
  while (v == SafeStop::Verdict::kMoving) {
    const JointVector q = r.step();
    ++ticks;
    EXPECT_LE(slew_ratio(arm, prev, q), 1.0 + kEps) << "tick " << ticks;
    EXPECT_EQ(q[control::idx(Joint::kClaw)], 1.0) << "the claw keeps its grip until the pose is reached";
    prev = q;
    v = stop.observe(r.tick->last_output(), r.clock.now_us());
  }
  ASSERT_EQ(v, SafeStop::Verdict::kReached);
  EXPECT_EQ(ticks, 300);
  EXPECT_LE(stop.elapsed_us(r.clock.now_us()), stop.budget_us());
  // What the servo holds when the outputs would go off: the safe pose, claw still closed.
  const JointVector target = shutdown_target(arm, cfg.fsm, ramp.from);
  EXPECT_LT((r.tick->last_output().joints - target).cwiseAbs().maxCoeff(), kEps);
  const auto want = arm.joints_to_pulses_us(target);
  r.world->with([&](sim::World& w) {
    for (std::uint32_t i = 0; i < arm.actuator_count(); ++i) {
      const double step_us = w.config().arm.channels[i].actuator.pulse_step_us;
      EXPECT_NEAR(w.arm().servo(i).quantized_pulse_us(), want[i], step_us + 1.0) << "actuator " << i;
    }
  });
}

TEST(SafeStop, TheBudgetRunsOutWhenTheSafePoseIsNeverCommanded) {
  control::ControlConfig cfg;
  const control::ArmModel arm(cfg.arm);
  SafeStop stop(arm, cfg.fsm, 20'000, 1'000'000);
  stop.begin(arm.home_pose(), 0);
  control::TickOutput idle;
  idle.joints = arm.home_pose();
  EXPECT_EQ(stop.observe(idle, stop.budget_us() - 1), SafeStop::Verdict::kMoving);
  EXPECT_EQ(stop.observe(idle, stop.budget_us()), SafeStop::Verdict::kBudgetOut);
}

TEST(SafeStop, TheDefaultWorstCaseFitsTheDefaultStopTimeout) {
  control::ControlConfig cfg;
  const control::ArmModel arm(cfg.arm);
  const RunSection run;
  const std::int64_t need_ms =
      worst_shutdown_move_ticks(arm, cfg.fsm) * 20 + run.shutdown_margin_ms + kShutdownExitAllowanceMs;
  EXPECT_LE(need_ms, run.stop_timeout_ms);
  // The old fixed 3 s cut the worst move short by half.
  EXPECT_GT(worst_shutdown_move_ticks(arm, cfg.fsm) * 20, 3'000);
}
