#include "grasp/app/servo_calibration.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_servo.hpp"
#include "grasp/control/config.hpp"
#include "grasp/hal/clock.hpp"

namespace grasp::app {
namespace {

using K = JogCommand::Kind;

JogCommand cmd(std::string_view line) {
  auto c = parse_jog_command(line);
  EXPECT_TRUE(c.ok() && c->has_value()) << line;
  return **c;
}

struct CalibrationFixture : ::testing::Test {
  control::ArmConfig arm = control::default_arm_config();
  testing::FakeServo servo{7};
  hal::ManualClock clock{0};
  ServoCalibrator cal{arm, servo, clock, 50.0};

  std::string run(std::string_view line) {
    auto r = cal.apply(cmd(line));
    EXPECT_TRUE(r.ok()) << line << ": " << r.error().message;
    return r.ok() ? *r : std::string();
  }
};

TEST_F(CalibrationFixture, ChannelMovesAreSlewLimitedAndPrintThePulse) {
  ASSERT_TRUE(cal.start().ok());
  EXPECT_EQ(servo.last[3], 1500);  // gantry_x at its home pulse
  EXPECT_EQ(run("ch gantry_x"), "ch 3 gantry_x: selected, at 1500 us");
  // 100 us at 10 us per tick.
  EXPECT_EQ(run("- 100"), "ch 3 gantry_x: 1400 us (10 ticks)");
  EXPECT_EQ(clock.now_us(), 200'000);
  EXPECT_EQ(servo.last[3], 1400);
  EXPECT_EQ(run("claw= 3000"), "ch 6 claw: 2500 us (150 ticks), clamped to [500, 2500]");
  EXPECT_EQ(cal.selected(), 6u);
  EXPECT_EQ(run("0+ 15"), "ch 0 base_yaw: 1515 us (2 ticks)");
  auto bad = cal.apply(cmd("ch elbow"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message,
            "unknown channel \"elbow\" (0..6 or base_yaw, wrist_a, wrist_b, gantry_x, gantry_y, gantry_z, claw)");
}

TEST_F(CalibrationFixture, MarksBecomeTheActuatorsSectionAndItRoundTrips) {
  ASSERT_TRUE(cal.start().ok());
  run("ch gantry_x");
  run("= 620");
  EXPECT_EQ(run("mark min"), "ch 3 gantry_x: min = 620 us");
  run("= 2380");
  run("mark max");
  run("= 640");
  run("mark neutral");
  EXPECT_EQ(run("reverse"), "ch 3 gantry_x: direction reversed");
  run("ch claw");
  run("= 2100");
  run("mark min");  // a reversed claw: "min" (open) is the larger pulse
  run("= 1100");
  run("mark max");
  run("= 2100");
  run("mark neutral");

  auto section = cal.section();
  ASSERT_TRUE(section.ok()) << section.error().message;
  auto parsed = control::parse_control_config((*section)["control"]);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  const auto& x = parsed->arm.actuators[3];
  EXPECT_EQ(x.name, "gantry_x");
  EXPECT_DOUBLE_EQ(x.pulse_min_us, 620.0);
  EXPECT_DOUBLE_EQ(x.pulse_max_us, 2380.0);
  EXPECT_DOUBLE_EQ(x.neutral_us, 640.0);
  EXPECT_DOUBLE_EQ(x.us_per_unit, -arm.actuators[3].us_per_unit);
  EXPECT_EQ(x.mix, arm.actuators[3].mix);
  const auto& claw = parsed->arm.actuators[6];
  EXPECT_DOUBLE_EQ(claw.pulse_min_us, 1100.0);
  EXPECT_DOUBLE_EQ(claw.pulse_max_us, 2100.0);
  // Untouched channels keep the config's values exactly.
  EXPECT_DOUBLE_EQ(parsed->arm.actuators[0].neutral_us, arm.actuators[0].neutral_us);
  EXPECT_EQ(parsed->arm.actuator_count, 7u);
  // Written again from what was read, the section is the same JSON.
  EXPECT_EQ(control::to_json(*parsed)["arm"]["actuators"], (*section)["control"]["arm"]["actuators"]);

  const std::string summary = cal.summary();
  EXPECT_NE(summary.find("ch 3 gantry_x   min 620 max 2380 neutral 640 us, reversed"), std::string::npos) << summary;
  EXPECT_NE(summary.find("ch 0 base_yaw   not calibrated (kept from the config)"), std::string::npos) << summary;
}

TEST_F(CalibrationFixture, ANeutralOutsideTheMarkedRangeIsRefused) {
  ASSERT_TRUE(cal.start().ok());
  run("ch 1");
  run("= 1000");
  run("mark min");
  run("= 1200");
  run("mark max");
  auto s = cal.section();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "channel 1 (wrist_a): neutral 1500 us is outside [1000, 1200]");
}

TEST(ServoCalibration, MergeReplacesOnlyTheActuators) {
  const nlohmann::json file = {{"link", {{"host", "h"}}}, {"control", {{"fsm", {{"grasp_ms", 5}}}}}};
  const nlohmann::json section = {{"control", {{"arm", {{"actuators", {{{"name", "a"}}}}}}}}};
  const nlohmann::json merged = merge_actuators(file, section);
  EXPECT_EQ(merged["link"]["host"], "h");
  EXPECT_EQ(merged["control"]["fsm"]["grasp_ms"], 5);
  EXPECT_EQ(merged["control"]["arm"]["actuators"][0]["name"], "a");
}

}  // namespace
}  // namespace grasp::app
