// FirmwareLoop: the experiments run grasp-fw's own ControlTick over the sim's servo twin, so what
// reaches the twin is what the daemon would write: pulses clamped to the servo limits.
#include "grasp/experiments/firmware_loop.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "grasp/experiments/sim_config.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/sim_hal.hpp"

namespace grasp::experiments {
namespace {

constexpr std::size_t kYaw = 0;  // sim channel order: yaw, wrist a, wrist b, gantry x, y, z, claw
constexpr std::size_t kClaw = 6;

std::shared_ptr<sim::SimWorld> make_world(const sim::WorldConfig& wcfg) {
  sim::ScenarioSpec ss;
  ss.level = sim::Level::kEasy;
  ss.target = "pink bottle";
  ss.seed = 1;
  auto scenario = sim::generate_scenario(ss);
  EXPECT_TRUE(scenario.ok());
  scenario->arm_start = search_start_pose();
  auto world = sim::World::create(wcfg, *scenario);
  EXPECT_TRUE(world.ok()) << world.error().describe();
  return std::make_shared<sim::SimWorld>(std::move(*world));
}

Status no_step(std::int64_t) { return {}; }

TEST(FirmwareLoop, OutOfRangePulsesReachTheServoTwinClampedToTheServoLimits) {
  // A twin whose yaw and claw servos would take pulses beyond 500-2500 us, so only the loop's
  // own clamp (app::to_pulse_us, as on the Pi) can keep them in range.
  sim::WorldConfig wcfg = experiment_world_config();
  for (std::size_t ch : {kYaw, kClaw}) {
    wcfg.arm.channels[ch].actuator.pulse_min_us = 100.0;
    wcfg.arm.channels[ch].actuator.pulse_max_us = 2900.0;
  }
  auto world = make_world(wcfg);
  sim::SimServoOutput servo(world);
  // A miscalibrated actuator table: the controller itself commands 200 us for yaw 0 and 2800 us
  // for the open claw (its own limits, copied from the twin, allow 100-2900 us).
  control::ControlConfig cfg = control_config_for_sim(wcfg, LatencyConfig{});
  cfg.arm.actuators[kYaw].neutral_us = 200.0;
  cfg.arm.actuators[kClaw].neutral_us = 2800.0;
  auto loop = FirmwareLoop::create(cfg, servo);
  ASSERT_TRUE(loop.ok()) << loop.error().describe();
  const FirmwareLoop::Stepper step = no_step;
  ASSERT_TRUE((*loop)->tick(step));

  const control::TickOutput& out = (*loop)->output();
  ASSERT_NEAR(out.pulses_us[kYaw], 200.0, 1.0);  // what the controller asked for
  ASSERT_NEAR(out.pulses_us[kClaw], 2800.0, 1.0);
  EXPECT_EQ((*loop)->servo_errors(), 0u);  // accepted by the twin's hal::pulses_valid check
  const double step_us = wcfg.arm.channels[kYaw].actuator.pulse_step_us;
  world->with([&](sim::World& w) {
    EXPECT_NEAR(w.arm().servo(kYaw).quantized_pulse_us(), hal::kMinPulseUs, step_us);
    EXPECT_NEAR(w.arm().servo(kClaw).quantized_pulse_us(), hal::kMaxPulseUs, step_us);
  });
}

TEST(FirmwareLoop, EachTickStepsTimeToTheLoopDeadlineAndStartsTheTaskByCommand) {
  const sim::WorldConfig wcfg = experiment_world_config();
  auto world = make_world(wcfg);
  sim::SimServoOutput servo(world);
  auto loop = FirmwareLoop::create(control_config_for_sim(wcfg, LatencyConfig{}), servo);
  ASSERT_TRUE(loop.ok()) << loop.error().describe();
  control::Task task;
  task.group_count = 1;
  task.groups[0].max_objects = 1;
  (*loop)->start_task(task, {"pink bottle"});
  EXPECT_EQ((*loop)->state(), control::TaskState::kIdle);  // the command waits for the next tick

  std::vector<std::int64_t> deadlines;
  const FirmwareLoop::Stepper step = [&](std::int64_t d) {
    deadlines.push_back(d);
    world->step_to(d);
    return Status{};
  };
  for (int i = 0; i < 3; ++i) ASSERT_TRUE((*loop)->tick(step));
  EXPECT_EQ(deadlines, (std::vector<std::int64_t>{kLoopPeriodUs, 2 * kLoopPeriodUs, 3 * kLoopPeriodUs}));
  EXPECT_EQ((*loop)->now_us(), 3 * kLoopPeriodUs);
  EXPECT_EQ(world->now_us(), 3 * kLoopPeriodUs);
  EXPECT_NE((*loop)->state(), control::TaskState::kIdle);
  EXPECT_EQ(servo.writes(), 3u);  // one servo frame per tick

  // Replies go through the bridge: only the task's queries become observations.
  link::DetectionUpdate u;
  u.capture_us = 2 * kLoopPeriodUs;
  u.msg.detections = {Detection{"pink bottle", Box{0.5, 0.5, 0.1, 0.1}, 0.9},
                      Detection{"blue cup", Box{0.2, 0.2, 0.1, 0.1}, 0.9}};
  (*loop)->deliver(u);
  EXPECT_EQ((*loop)->last_detections().count, 1u);
  EXPECT_EQ((*loop)->last_detections().capture_us, 2 * kLoopPeriodUs);
}

TEST(FirmwareLoop, AStepperErrorIsReturnedFromTheTick) {
  const sim::WorldConfig wcfg = experiment_world_config();
  auto world = make_world(wcfg);
  sim::SimServoOutput servo(world);
  auto loop = FirmwareLoop::create(control_config_for_sim(wcfg, LatencyConfig{}), servo);
  ASSERT_TRUE(loop.ok());
  const FirmwareLoop::Stepper fail = [](std::int64_t) -> Status { return make_error(ErrorCode::kIo, "render failed"); };
  const Status s = (*loop)->tick(fail);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message, "render failed");
}

TEST(FirmwareLoop, ServoWithAnotherChannelCountIsRefused) {
  sim::WorldConfig wcfg = experiment_world_config();
  auto world = make_world(wcfg);
  sim::SimServoOutput servo(world);
  control::ControlConfig cfg = control_config_for_sim(wcfg, LatencyConfig{});
  cfg.arm.actuator_count -= 1;
  auto loop = FirmwareLoop::create(cfg, servo);
  ASSERT_FALSE(loop.ok());
  EXPECT_NE(loop.error().message.find("channels"), std::string::npos) << loop.error().message;
}

}  // namespace
}  // namespace grasp::experiments
