// Absent hardware must give a clear error naming the device, never a crash.
#include <gtest/gtest.h>

#include <filesystem>

#include "grasp/hal/gpiod_servo.hpp"
#include "grasp/hal/pca9685.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;

TEST(AbsentDevice, I2cBusErrorNamesThePathAndHowToEnableIt) {
  auto dev = open_linux_i2c("/dev/i2c-99", 0x40);
  ASSERT_FALSE(dev.ok());
  EXPECT_EQ(dev.error().code, ErrorCode::kNotFound);
  EXPECT_NE(dev.error().message.find("servo: /dev/i2c-99 not found"), std::string::npos);
  EXPECT_NE(dev.error().message.find("dtparam=i2c_arm=on"), std::string::npos);
}

TEST(AbsentDevice, GpioChipErrorNamesThePath) {
  auto lines = open_gpiod_lines("gpiochip99", {17});
  ASSERT_FALSE(lines.ok());
  EXPECT_EQ(lines.error().code, ErrorCode::kNotFound);
  EXPECT_NE(lines.error().message.find("/dev/gpiochip99 not found"), std::string::npos);
  SteadyClock clock;
  auto servo = create_gpiod_servo(clock, {.chip = "/dev/gpiochip99", .line_offsets = {17}});
  ASSERT_FALSE(servo.ok());
  EXPECT_NE(servo.error().message.find("/dev/gpiochip99"), std::string::npos);
}
