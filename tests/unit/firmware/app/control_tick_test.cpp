#include <gtest/gtest.h>

#include <cmath>

#include "fake_servo.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/control/config.hpp"

using namespace grasp::app;
using grasp::app::testing::FakeServo;
namespace control = grasp::control;

namespace {

TickInfo tick_at(std::uint64_t n, std::int64_t period = 20'000) {
  const std::int64_t t = static_cast<std::int64_t>(n + 1) * period;
  return {n, t, t, period};
}

void run_tick(ControlTick& t, const TickInfo& i) {
  t.read(i);
  t.update(i);
  t.write(i);
}

control::DetectionFrame frame_at(std::int64_t capture_us, double cx, double cy, double w = 0.1) {
  control::DetectionFrame f;
  f.capture_us = capture_us;
  f.push({0, grasp::Box{cx, cy, w, w}, 0.9});
  return f;
}

struct Rig {
  control::ControlConfig cfg;
  control::TaskController ctl{cfg};
  FakeServo servo{ctl.arm().actuator_count()};
  ControlIo io;
  std::unique_ptr<ControlTick> tick = ControlTick::create(ctl, servo, io).value();
};

}  // namespace

TEST(ControlTick, RefusesAServoWithTheWrongChannelCount) {
  control::ControlConfig cfg;
  control::TaskController ctl(cfg);
  FakeServo servo(ctl.arm().actuator_count() + 1);
  ControlIo io;
  auto t = ControlTick::create(ctl, servo, io);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find("actuators but the servo backend has"), std::string::npos);
}

TEST(ControlTick, WritesTheControllersPulsesRoundedToMicroseconds) {
  Rig r;
  run_tick(*r.tick, tick_at(0));
  const auto& out = r.tick->last_output();
  ASSERT_EQ(r.servo.writes, 1u);
  for (std::uint32_t i = 0; i < out.actuator_count; ++i) {
    EXPECT_EQ(r.servo.last[i], static_cast<std::uint16_t>(std::lround(out.pulses_us[i]))) << "actuator " << i;
  }
}

TEST(ControlTick, TaskCommandIsAppliedOnceAndDetectionsDriveTheFsm) {
  Rig r;
  TaskCommand cmd;
  cmd.seq = 1;
  cmd.kind = TaskCommand::Kind::kStart;
  cmd.task.group_count = 1;
  r.io.commands.put(cmd);
  r.io.link_up.store(true);
  run_tick(*r.tick, tick_at(0));
  EXPECT_NE(r.tick->last_output().state, control::TaskState::kIdle);
  // Fresh detections of group 0 reach the FSM unchanged: once the gantry has settled at the
  // search station (frames captured while it travels are ignored), it goes for the target.
  bool went_for_it = false;
  for (std::uint64_t n = 1; n < 1500 && !went_for_it; ++n) {
    const auto info = tick_at(n);
    r.io.detections.put(frame_at(info.wake_us - 1000, 0.7, 0.5));
    run_tick(*r.tick, info);
    const auto s = r.tick->last_output().state;
    went_for_it =
        (s == control::TaskState::kAlign || s == control::TaskState::kApproach) && r.tick->last_output().has_target;
  }
  EXPECT_TRUE(went_for_it) << control::to_string(r.tick->last_output().state);
}

TEST(ControlTick, ServoFailureFaultsTheControllerOnTheNextTick) {
  Rig r;
  run_tick(*r.tick, tick_at(0));
  r.servo.fail = true;
  run_tick(*r.tick, tick_at(1));
  EXPECT_EQ(r.tick->servo_errors(), 1u);
  run_tick(*r.tick, tick_at(2));
  EXPECT_EQ(r.tick->last_output().state, control::TaskState::kFault);
  EXPECT_EQ(r.tick->last_output().fault, control::FaultCode::kServo);
}

TEST(ControlTick, ExternalEmergencyStopFaults) {
  Rig r;
  r.io.external_fault.store(static_cast<std::uint8_t>(control::FaultCode::kEmergencyStop));
  run_tick(*r.tick, tick_at(0));
  EXPECT_EQ(r.tick->last_output().state, control::TaskState::kFault);
  EXPECT_EQ(r.tick->last_output().fault, control::FaultCode::kEmergencyStop);
}

TEST(ControlTick, TelemetryCarriesTheLatestOutput) {
  Rig r;
  run_tick(*r.tick, tick_at(0));
  run_tick(*r.tick, tick_at(1));
  ASSERT_TRUE(r.io.telemetry.refresh());
  EXPECT_EQ(r.io.telemetry.latest().state, r.tick->last_output().state);
  EXPECT_EQ(r.io.telemetry.published(), 2u);
}

TEST(ControlTick, PulseConversionClampsAndMapsNanToNoPulse) {
  EXPECT_EQ(to_pulse_us(1499.6), 1500);
  EXPECT_EQ(to_pulse_us(100.0), 500);
  EXPECT_EQ(to_pulse_us(9000.0), 2500);
  EXPECT_EQ(to_pulse_us(std::nan("")), 0);
}
