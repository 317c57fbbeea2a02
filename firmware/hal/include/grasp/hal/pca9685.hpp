#pragma once
// PCA9685 16-channel PWM controller over I2C. The register logic talks to an I2cDevice so a
// fake can record the exact byte sequence; LinuxI2cDevice is the /dev/i2c-N implementation.
//
// start(): read MODE1 (old); awake = old & ~(RESTART | SLEEP); MODE1 <- awake | SLEEP;
// PRESCALE <- round(osc/(4096*f)) - 1 (only legal while asleep); MODE1 <- awake (restore);
// wait 5 ms on the Clock (oscillator start-up); MODE1 <- awake | RESTART | AI;
// MODE2 <- OUTDRV (totem pole); ALL_LED full OFF, so every channel starts with no pulse.
// write_pulses_us(): one auto-increment burst from LEDn_ON_L covering all channels
// (1 + 4*N bytes); pulse 0 sets the channel's full-OFF bit. Allocation-free; blocks for the bus
// transfer only (about 1.5 ms for 4 channels at 100 kHz).
// stop(): ALL_LED full OFF, then SLEEP.

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"

namespace grasp::hal {

class I2cDevice {
 public:
  virtual ~I2cDevice() = default;
  // One bus transaction: START, address+W, bytes..., STOP. bytes[0] is the register address.
  virtual ErrorCode write(std::span<const std::uint8_t> bytes) noexcept = 0;
  // Register read: write reg, repeated START, read one byte.
  virtual ErrorCode read_register(std::uint8_t reg, std::uint8_t& value) noexcept = 0;
};

// /dev/i2c-N with ioctl(I2C_SLAVE, address). Absent bus: "servo: /dev/i2c-1 not found (is I2C
// enabled? dtparam=i2c_arm=on)".
Result<std::unique_ptr<I2cDevice>> open_linux_i2c(const std::string& bus_path, std::uint8_t address);

namespace pca9685 {
inline constexpr std::uint8_t kMode1 = 0x00;
inline constexpr std::uint8_t kMode2 = 0x01;
inline constexpr std::uint8_t kLed0OnL = 0x06;
inline constexpr std::uint8_t kAllLedOnL = 0xFA;
inline constexpr std::uint8_t kPrescale = 0xFE;
inline constexpr std::uint8_t kRestart = 0x80;
inline constexpr std::uint8_t kAutoIncrement = 0x20;
inline constexpr std::uint8_t kSleep = 0x10;
inline constexpr std::uint8_t kAllCall = 0x01;
inline constexpr std::uint8_t kOutDrv = 0x04;
inline constexpr std::uint8_t kFullBit = 0x10;  // bit 4 of LEDn_ON_H / LEDn_OFF_H
inline constexpr double kNominalOscHz = 25'000'000.0;

// prescale = round(osc / (4096 * f)) - 1, clamped to the chip's [3, 255].
[[nodiscard]] std::uint8_t prescale_for(double osc_hz, double pwm_hz) noexcept;
// Actual output frequency for a prescale value.
[[nodiscard]] double frequency_for(double osc_hz, std::uint8_t prescale) noexcept;
// Pulse width in µs -> OFF tick count (0..4095) at the actual frequency.
[[nodiscard]] std::uint16_t ticks_for_pulse(double pulse_us, double actual_pwm_hz) noexcept;
}  // namespace pca9685

struct Pca9685Options {
  std::size_t channels = 4;                // channels 0..channels-1 are driven
  double osc_hz = pca9685::kNominalOscHz;  // calibrate: boards are often ~27 MHz
  double pwm_hz = 50.0;
};

class Pca9685Servo final : public ServoOutput {
 public:
  static Result<std::unique_ptr<Pca9685Servo>> create(Clock& clock, std::unique_ptr<I2cDevice> device,
                                                      Pca9685Options options = {});
  ~Pca9685Servo() override;

  [[nodiscard]] std::size_t channel_count() const noexcept override { return options_.channels; }
  Status start() override;
  ErrorCode write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] double actual_pwm_hz() const noexcept { return actual_hz_; }

 private:
  Pca9685Servo(Clock& clock, std::unique_ptr<I2cDevice> device, Pca9685Options options);
  Clock& clock_;
  std::unique_ptr<I2cDevice> device_;
  Pca9685Options options_;
  double actual_hz_;
  bool started_ = false;
};

}  // namespace grasp::hal
