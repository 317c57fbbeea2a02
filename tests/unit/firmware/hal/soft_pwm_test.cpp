#include <gtest/gtest.h>

#include <array>

#include "fakes.hpp"
#include "grasp/hal/soft_pwm.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;
using grasp::hal::testing::Edge;
using grasp::hal::testing::RecordingLine;

namespace {

struct Rig {
  explicit Rig(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      logs.emplace_back();
    }
    for (std::size_t i = 0; i < n; ++i) lines.push_back(std::make_unique<RecordingLine>(clock, logs[i]));
    for (auto& l : lines) raw.push_back(l.get());
  }
  ManualClock clock{0};
  std::vector<std::vector<Edge>> logs;
  std::vector<std::unique_ptr<RecordingLine>> lines;
  std::vector<GpioLine*> raw;
};

}  // namespace

TEST(SoftPwmScheduler, EachLineIsHighForExactlyItsPulseFromTheFrameStart) {
  Rig rig(3);
  SoftPwmScheduler s(rig.clock, rig.raw);
  PulseFrame p{};
  p[0] = 1500;
  p[1] = 1000;
  p[2] = 2500;
  constexpr std::int64_t kStart = 40'000;
  EXPECT_EQ(s.run_frame(kStart, p), 0);
  for (std::size_t ch = 0; ch < 3; ++ch) {
    ASSERT_EQ(rig.logs[ch].size(), 2u) << "channel " << ch;
    EXPECT_EQ(rig.logs[ch][0], (Edge{kStart, true}));
    EXPECT_EQ(rig.logs[ch][1], (Edge{kStart + p[ch], false}));
  }
}

TEST(SoftPwmScheduler, ZeroPulseKeepsTheLineLow) {
  Rig rig(2);
  SoftPwmScheduler s(rig.clock, rig.raw);
  PulseFrame p{};
  p[1] = 800;
  s.run_frame(0, p);
  EXPECT_TRUE(rig.logs[0].empty());
  ASSERT_EQ(rig.logs[1].size(), 2u);
  EXPECT_EQ(rig.logs[1][1].t_us - rig.logs[1][0].t_us, 800);
}

TEST(SoftPwmScheduler, FramesRepeatAtTheServoPeriod) {
  Rig rig(1);
  SoftPwmScheduler s(rig.clock, rig.raw);
  PulseFrame p{};
  p[0] = 1200;
  for (int f = 0; f < 5; ++f) s.run_frame(f * s.frame_period_us(), p);
  ASSERT_EQ(rig.logs[0].size(), 10u);
  for (std::size_t f = 1; f < 5; ++f) {
    EXPECT_EQ(rig.logs[0][2 * f].t_us - rig.logs[0][2 * (f - 1)].t_us, kServoFramePeriodUs);
    EXPECT_TRUE(rig.logs[0][2 * f].high);
  }
}

TEST(SoftPwmScheduler, LateWakeUpsShiftEdgesButNeverShortenAPulse) {
  Rig rig(2);
  rig.clock.set_sleep_overshoot_us(30);  // every wake-up is 30 µs late
  SoftPwmScheduler s(rig.clock, rig.raw);
  PulseFrame p{};
  p[0] = 1000;
  p[1] = 2000;
  s.run_frame(20'000, p);
  for (std::size_t ch = 0; ch < 2; ++ch) {
    const auto width = rig.logs[ch][1].t_us - rig.logs[ch][0].t_us;
    EXPECT_GE(width, p[ch]) << "channel " << ch;
    EXPECT_LE(width, p[ch] + 30) << "channel " << ch;
  }
}

TEST(SoftPwmServo, RejectsWrongChannelCountAndOutOfRangePulses) {
  SteadyClock clock;
  std::vector<Edge> log;
  std::vector<std::unique_ptr<GpioLine>> lines;
  lines.push_back(std::make_unique<RecordingLine>(clock, log));
  lines.push_back(std::make_unique<RecordingLine>(clock, log));
  auto servo = SoftPwmServo::create(clock, std::move(lines));
  ASSERT_TRUE(servo.ok());
  const std::array<std::uint16_t, 2> ok{1500, 0};
  const std::array<std::uint16_t, 2> low{1500, 499};
  const std::array<std::uint16_t, 2> high{2501, 1500};
  const std::array<std::uint16_t, 1> short_{1500};
  EXPECT_EQ((*servo)->write_pulses_us(ok), ErrorCode::kOk);
  EXPECT_EQ((*servo)->write_pulses_us(low), ErrorCode::kInvalidArgument);
  EXPECT_EQ((*servo)->write_pulses_us(high), ErrorCode::kInvalidArgument);
  EXPECT_EQ((*servo)->write_pulses_us(short_), ErrorCode::kInvalidArgument);
}

TEST(SoftPwmServo, CreateRefusesNoLines) {
  SteadyClock clock;
  auto servo = SoftPwmServo::create(clock, {});
  ASSERT_FALSE(servo.ok());
  EXPECT_NE(servo.error().message.find("1..16 lines"), std::string::npos);
}

TEST(SoftPwmServo, StopLeavesEveryLineLow) {
  SteadyClock clock;
  std::vector<Edge> log;
  std::vector<std::unique_ptr<GpioLine>> lines;
  lines.push_back(std::make_unique<RecordingLine>(clock, log));
  auto* line = static_cast<RecordingLine*>(lines.back().get());
  auto servo = SoftPwmServo::create(clock, std::move(lines));
  ASSERT_TRUE(servo.ok());
  ASSERT_TRUE((*servo)->start().ok());
  const std::array<std::uint16_t, 1> p{2000};
  EXPECT_EQ((*servo)->write_pulses_us(p), ErrorCode::kOk);
  (*servo)->stop();
  EXPECT_FALSE(line->level_);
  ASSERT_FALSE(log.empty());
  EXPECT_FALSE(log.back().high);
}
