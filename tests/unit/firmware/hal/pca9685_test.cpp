#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "fakes.hpp"
#include "grasp/hal/pca9685.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;
using grasp::hal::testing::RecordingI2c;
using Bytes = std::vector<std::uint8_t>;

TEST(Pca9685Math, PrescaleAt50HzIs121ForTheNominalOscillator) {
  EXPECT_EQ(pca9685::prescale_for(25e6, 50.0), 121);
  // A calibrated 27 MHz board: round(27e6 / 204800) - 1 = 132 - 1.
  EXPECT_EQ(pca9685::prescale_for(27e6, 50.0), 131);
  EXPECT_EQ(pca9685::prescale_for(25e6, 5000.0), 3);  // clamped to the chip's minimum
}

TEST(Pca9685Math, PulseTicksUseTheActualNotTheRequestedFrequency) {
  const double f = pca9685::frequency_for(25e6, 121);  // 50.03 Hz
  EXPECT_NEAR(f, 25e6 / (4096.0 * 122.0), 1e-9);
  // 1500 µs of a 1/f period of 4096 ticks.
  EXPECT_EQ(pca9685::ticks_for_pulse(1500, f), std::lround(1500e-6 * f * 4096));
  EXPECT_EQ(pca9685::ticks_for_pulse(1e6, f), 4095);
}

TEST(Pca9685Servo, StartWritesPrescaleOnlyWhileAsleepThenRestartsAfter5ms) {
  ManualClock clock(1000);
  auto dev = std::make_unique<RecordingI2c>(clock);
  auto* fake = dev.get();
  auto servo = Pca9685Servo::create(clock, std::move(dev), {.channels = 4, .osc_hz = 25e6, .pwm_hz = 50});
  ASSERT_TRUE(servo.ok());
  ASSERT_TRUE((*servo)->start().ok());
  const auto& w = fake->writes;
  ASSERT_EQ(w.size(), 6u);
  // Power-on MODE1 is 0x11 (SLEEP | ALLCALL): stay asleep with ALLCALL, set prescale, wake.
  EXPECT_EQ(w[0].bytes, (Bytes{0x00, 0x11}));
  EXPECT_EQ(w[1].bytes, (Bytes{0xFE, 121}));
  EXPECT_EQ(w[2].bytes, (Bytes{0x00, 0x01}));
  EXPECT_EQ(w[3].bytes, (Bytes{0x00, 0x01 | 0x80 | 0x20}));  // RESTART | AI
  EXPECT_GE(w[3].t_us - w[2].t_us, 5000);
  EXPECT_EQ(w[4].bytes, (Bytes{0x01, 0x04}));           // MODE2: totem-pole outputs
  EXPECT_EQ(w[5].bytes, (Bytes{0xFA, 0, 0, 0, 0x10}));  // all channels full OFF
}

TEST(Pca9685Servo, PulsesGoOutAsOneAutoIncrementBurst) {
  ManualClock clock(0);
  auto dev = std::make_unique<RecordingI2c>(clock);
  auto* fake = dev.get();
  auto servo = Pca9685Servo::create(clock, std::move(dev), {.channels = 3});
  ASSERT_TRUE(servo.ok());
  ASSERT_TRUE((*servo)->start().ok());
  fake->writes.clear();
  const std::array<std::uint16_t, 3> p{1500, 0, 2500};
  ASSERT_EQ((*servo)->write_pulses_us(p), ErrorCode::kOk);
  ASSERT_EQ(fake->writes.size(), 1u);
  const double f = (*servo)->actual_pwm_hz();
  const auto t0 = pca9685::ticks_for_pulse(1500, f), t2 = pca9685::ticks_for_pulse(2500, f);
  const Bytes expect{0x06, 0, 0, static_cast<std::uint8_t>(t0 & 0xFF), static_cast<std::uint8_t>(t0 >> 8), 0, 0, 0,
                     0x10, 0, 0, static_cast<std::uint8_t>(t2 & 0xFF), static_cast<std::uint8_t>(t2 >> 8)};
  EXPECT_EQ(fake->writes[0].bytes, expect);
}

TEST(Pca9685Servo, CalibratedOscillatorChangesPrescale) {
  ManualClock clock(0);
  auto dev = std::make_unique<RecordingI2c>(clock);
  auto* fake = dev.get();
  auto servo = Pca9685Servo::create(clock, std::move(dev), {.channels = 1, .osc_hz = 27e6});
  ASSERT_TRUE(servo.ok());
  ASSERT_TRUE((*servo)->start().ok());
  EXPECT_EQ(fake->writes[1].bytes, (Bytes{0xFE, 131}));
  EXPECT_NEAR((*servo)->actual_pwm_hz(), 50.0, 0.3);
}

TEST(Pca9685Servo, InvalidPulsesWriteNothing) {
  ManualClock clock(0);
  auto dev = std::make_unique<RecordingI2c>(clock);
  auto* fake = dev.get();
  auto servo = Pca9685Servo::create(clock, std::move(dev), {.channels = 2});
  ASSERT_TRUE((*servo)->start().ok());
  fake->writes.clear();
  const std::array<std::uint16_t, 2> bad{1500, 3000};
  EXPECT_EQ((*servo)->write_pulses_us(bad), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(fake->writes.empty());
}

TEST(Pca9685Servo, StopTurnsAllOffThenSleeps) {
  ManualClock clock(0);
  auto dev = std::make_unique<RecordingI2c>(clock);
  auto* fake = dev.get();
  auto servo = Pca9685Servo::create(clock, std::move(dev), {.channels = 2});
  ASSERT_TRUE((*servo)->start().ok());
  fake->writes.clear();
  (*servo)->stop();
  ASSERT_EQ(fake->writes.size(), 2u);
  EXPECT_EQ(fake->writes[0].bytes, (Bytes{0xFA, 0, 0, 0, 0x10}));
  EXPECT_EQ(fake->writes[1].bytes[0], 0x00);
  EXPECT_TRUE(fake->writes[1].bytes[1] & 0x10);
}

TEST(Pca9685Servo, SilentChipGivesAClearError) {
  ManualClock clock(0);
  auto dev = std::make_unique<RecordingI2c>(clock);
  dev->fail_reads = true;
  auto servo = Pca9685Servo::create(clock, std::move(dev), {});
  auto st = (*servo)->start();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("PCA9685 does not answer"), std::string::npos);
}

TEST(Pca9685Servo, CreateRejectsChannelCountOutOfRange) {
  ManualClock clock(0);
  auto servo = Pca9685Servo::create(clock, std::make_unique<RecordingI2c>(clock), {.channels = 17});
  ASSERT_FALSE(servo.ok());
  EXPECT_NE(servo.error().message.find("pca9685.channels must be in [1, 16]"), std::string::npos);
}
