#include <gtest/gtest.h>

#include <array>

#include "grasp/hal/sysfs_pwm.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;
using grasp::testing::read_text;
using grasp::testing::TempDir;
using grasp::testing::touch;
namespace fs = std::filesystem;

namespace {
// What the kernel creates for an exported channel.
void make_channel(const fs::path& chip, unsigned ch) {
  const fs::path d = chip / ("pwm" + std::to_string(ch));
  fs::create_directories(d);
  touch(d / "period", "0\n");
  touch(d / "duty_cycle", "0\n");
  touch(d / "enable", "0\n");
}
}  // namespace

TEST(SysfsPwmServo, StartProgramsPeriodAndEnableThenPulsesBecomeDutyNanoseconds) {
  TempDir tmp;
  const fs::path chip = tmp.path() / "pwmchip0";
  fs::create_directories(chip);
  touch(chip / "export");
  make_channel(chip, 0);
  make_channel(chip, 1);
  ManualClock clock;
  auto servo = SysfsPwmServo::create(clock, {.root = tmp.path().string(), .channels = {{0, 0}, {0, 1}}});
  ASSERT_TRUE(servo.ok()) << servo.error().message;
  ASSERT_TRUE((*servo)->start().ok());
  EXPECT_EQ(read_text(chip / "pwm0/period"), "20000000");
  EXPECT_EQ(read_text(chip / "pwm1/enable"), "1");
  EXPECT_EQ(read_text(chip / "export"), "");  // already exported: not touched
  const std::array<std::uint16_t, 2> p{1500, 2500};
  ASSERT_EQ((*servo)->write_pulses_us(p), ErrorCode::kOk);
  EXPECT_EQ(read_text(chip / "pwm0/duty_cycle"), "1500000");
  EXPECT_EQ(read_text(chip / "pwm1/duty_cycle"), "2500000");
  (*servo)->stop();
  EXPECT_EQ(read_text(chip / "pwm0/enable"), "0");
  EXPECT_EQ(std::stol(read_text(chip / "pwm1/duty_cycle")), 0);
}

TEST(SysfsPwmServo, ExportsAnAbsentChannelAndWaitsOnTheClockForIt) {
  TempDir tmp;
  const fs::path chip = tmp.path() / "pwmchip2";
  fs::create_directories(chip);
  touch(chip / "export");
  ManualClock clock;
  int sleeps = 0;
  // The "kernel" creates pwm1/ on the third poll.
  clock.set_on_sleep([&](std::int64_t, std::int64_t) {
    if (++sleeps == 3) make_channel(chip, 1);
  });
  auto servo = SysfsPwmServo::create(clock, {.root = tmp.path().string(), .channels = {{2, 1}}});
  ASSERT_TRUE(servo.ok());
  ASSERT_TRUE((*servo)->start().ok());
  EXPECT_EQ(read_text(chip / "export"), "1");
  EXPECT_EQ(sleeps, 3);
  EXPECT_EQ(read_text(chip / "pwm1/enable"), "1");
}

TEST(SysfsPwmServo, ExportThatNeverAppearsTimesOutNamingTheDirectory) {
  TempDir tmp;
  const fs::path chip = tmp.path() / "pwmchip0";
  fs::create_directories(chip);
  touch(chip / "export");
  ManualClock clock;
  auto servo = SysfsPwmServo::create(clock, {.root = tmp.path().string(), .channels = {{0, 0}}});
  auto st = (*servo)->start();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kTimeout);
  EXPECT_NE(st.error().message.find((chip / "pwm0").string()), std::string::npos);
  EXPECT_GE(clock.now_us(), 1'000'000);
}

TEST(SysfsPwmServo, AbsentChipNamesThePathAndTheOverlay) {
  TempDir tmp;
  ManualClock clock;
  auto servo = SysfsPwmServo::create(clock, {.root = tmp.path().string(), .channels = {{3, 0}}});
  ASSERT_FALSE(servo.ok());
  EXPECT_EQ(servo.error().code, ErrorCode::kNotFound);
  EXPECT_NE(servo.error().message.find((tmp.path() / "pwmchip3").string() + " not found"), std::string::npos);
  EXPECT_NE(servo.error().message.find("dtoverlay=pwm-2chan"), std::string::npos);
}

TEST(SysfsPwmServo, WriteBeforeStartIsRefused) {
  TempDir tmp;
  fs::create_directories(tmp.path() / "pwmchip0");
  ManualClock clock;
  auto servo = SysfsPwmServo::create(clock, {.root = tmp.path().string(), .channels = {{0, 0}}});
  const std::array<std::uint16_t, 1> p{1500};
  EXPECT_EQ((*servo)->write_pulses_us(p), ErrorCode::kIo);
}
