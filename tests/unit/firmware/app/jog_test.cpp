#include "grasp/app/jog.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/hal/clock.hpp"

namespace grasp::app {
namespace {

using control::Joint;
using K = JogCommand::Kind;

// Keeps every write, so a test can check each tick's step.
class RecordingServo final : public hal::ServoOutput {
 public:
  explicit RecordingServo(std::size_t n) : n_(n) {}
  [[nodiscard]] std::size_t channel_count() const noexcept override { return n_; }
  Status start() override { return {}; }
  ErrorCode write_pulses_us(std::span<const std::uint16_t> p) noexcept override {
    if (!hal::pulses_valid(p, n_)) return ErrorCode::kInvalidArgument;
    writes.emplace_back(p.begin(), p.end());
    return ErrorCode::kOk;
  }
  void stop() noexcept override {}
  std::vector<std::vector<std::uint16_t>> writes;

 private:
  std::size_t n_;
};

JogCommand parse(std::string_view line) {
  auto c = parse_jog_command(line);
  EXPECT_TRUE(c.ok()) << line << ": " << c.error().message;
  EXPECT_TRUE(c->has_value()) << line;
  return **c;
}

TEST(JogCommands, StepsSetsAndKeywordsParse) {
  const JogCommand a = parse("x+ 5");
  EXPECT_EQ(a.kind, K::kStep);
  EXPECT_EQ(a.target, "x");
  EXPECT_EQ(a.sign, 1);
  EXPECT_DOUBLE_EQ(*a.value, 5.0);
  const JogCommand b = parse("  claw-   # open a bit");
  EXPECT_EQ(b.kind, K::kStep);
  EXPECT_EQ(b.sign, -1);
  EXPECT_FALSE(b.value.has_value());
  const JogCommand c = parse("yaw= -30");
  EXPECT_EQ(c.kind, K::kSet);
  EXPECT_DOUBLE_EQ(*c.value, -30.0);
  EXPECT_EQ(parse("record shelf-left").arg, "shelf-left");
  EXPECT_EQ(parse("mark neutral").kind, K::kMark);
  EXPECT_EQ(parse("ch gantry_x").target, "gantry_x");
  EXPECT_EQ(parse("+ 20").target, "");
  auto blank = parse_jog_command("   # nothing");
  ASSERT_TRUE(blank.ok());
  EXPECT_FALSE(blank->has_value());
}

TEST(JogCommands, MistakesAreNamed) {
  EXPECT_EQ(parse_jog_command("fly").error().message, "unknown command \"fly\" (try: help)");
  EXPECT_EQ(parse_jog_command("x+ far").error().message, "\"x+ far\": far is not a number");
  EXPECT_EQ(parse_jog_command("x=").error().message, "\"x=\": = needs a value");
  EXPECT_EQ(parse_jog_command("mark top").error().message, "mark: must be min, max or neutral, got \"top\"");
  EXPECT_EQ(parse_jog_command("home now").error().message, "home: takes no argument");
}

struct JogFixture : ::testing::Test {
  control::ArmConfig arm = control::default_arm_config();
  RecordingServo servo{7};
  hal::ManualClock clock{0};
  Jogger jog{arm, servo, clock, 50.0};
};

TEST_F(JogFixture, StartWritesTheHomePulses) {
  ASSERT_TRUE(jog.start().ok());
  ASSERT_EQ(servo.writes.size(), 1u);
  // Home: yaw/wrist at neutral, gantry x 0.3 m (500 + 0.3 * 2000/0.6), claw open.
  EXPECT_EQ(servo.writes[0], (std::vector<std::uint16_t>{1500, 1500, 1500, 1500, 1250, 1567, 1000}));
  EXPECT_EQ(jog.pulses_text(),
            "base_yaw=1500 wrist_a=1500 wrist_b=1500 gantry_x=1500 gantry_y=1250 gantry_z=1567 claw=1000");
}

TEST_F(JogFixture, AStepMovesAtTheSlewLimitOneTickAtATime) {
  ASSERT_TRUE(jog.start().ok());
  auto m = jog.apply(parse("x+ 5"));
  ASSERT_TRUE(m.ok()) << m.error().describe();
  // 5 mm at 2 mm per tick: 3 ticks, 20 ms each on the injected clock.
  EXPECT_EQ(m->ticks, 3u);
  EXPECT_EQ(clock.now_us(), 60'000);
  EXPECT_NEAR(jog.pose()[static_cast<int>(Joint::kGantryX)], 0.305, 1e-12);
  EXPECT_FALSE(m->clamped);
  ASSERT_EQ(servo.writes.size(), 4u);
  EXPECT_EQ(servo.writes.back()[3], 1517);  // 500 + 0.305 * 2000 / 0.6
  EXPECT_EQ(jog.pulses_text(),
            "base_yaw=1500 wrist_a=1500 wrist_b=1500 gantry_x=1517 gantry_y=1250 gantry_z=1567 claw=1000");
}

TEST_F(JogFixture, ATargetBeyondTheLimitIsClampedAndNoTickExceedsTheSlew) {
  ASSERT_TRUE(jog.start().ok());
  auto m = jog.apply(parse("x+ 1000"));
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->clamped);
  EXPECT_EQ(m->clamp_note, "gantry_x_m clamped to its max 0.6");
  EXPECT_DOUBLE_EQ(jog.pose()[static_cast<int>(Joint::kGantryX)], 0.6);
  // 0.3 m at 2 mm per tick; a step rounded just under the limit in floating point may add one.
  EXPECT_GE(m->ticks, 150u);
  EXPECT_LE(m->ticks, 151u);
  EXPECT_EQ(servo.writes.back()[3], 2500);
  // 2 mm per tick is 6.67 us of gantry_x pulse: each write moves at most 7 us (rounding).
  for (std::size_t i = 1; i < servo.writes.size(); ++i)
    EXPECT_LE(std::abs(servo.writes[i][3] - servo.writes[i - 1][3]), 7) << i;

  auto yaw = jog.apply(parse("yaw= -200"));
  ASSERT_TRUE(yaw.ok());
  EXPECT_EQ(yaw->clamp_note, "yaw_deg clamped to its min -90");
  EXPECT_EQ(yaw->ticks, 30u);  // 90 deg at 3 deg per tick
  EXPECT_EQ(servo.writes.back()[0], 500);
}

TEST_F(JogFixture, HomeReturnsAndUnknownJointsAreRefused) {
  ASSERT_TRUE(jog.start().ok());
  ASSERT_TRUE(jog.apply(parse("claw+ 1")).ok());
  EXPECT_DOUBLE_EQ(jog.pose()[static_cast<int>(Joint::kClaw)], 1.0);
  auto h = jog.apply(parse("home"));
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(jog.pose(), jog.arm().home_pose());
  auto bad = jog.apply(parse("elbow+ 5"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "unknown joint \"elbow\" (one of yaw, pitch, roll, x, y, z, claw)");
  EXPECT_EQ(jog.pose_json()["gantry_x_m"], 0.3);
}

TEST(Jogger, AServoWithTheWrongChannelCountIsRefusedAtStart) {
  RecordingServo four(4);
  hal::ManualClock clock;
  Jogger jog(control::default_arm_config(), four, clock, 50.0);
  auto s = jog.start();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "jog: the arm has 7 actuators but the servo backend has 4 channels");
}

}  // namespace
}  // namespace grasp::app
