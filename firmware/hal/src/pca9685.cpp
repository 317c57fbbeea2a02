#include "grasp/hal/pca9685.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace grasp::hal {

namespace pca9685 {
std::uint8_t prescale_for(double osc_hz, double pwm_hz) noexcept {
  const double raw = std::round(osc_hz / (4096.0 * pwm_hz)) - 1.0;
  return static_cast<std::uint8_t>(std::clamp(raw, 3.0, 255.0));
}
double frequency_for(double osc_hz, std::uint8_t prescale) noexcept {
  return osc_hz / (4096.0 * (static_cast<double>(prescale) + 1.0));
}
std::uint16_t ticks_for_pulse(double pulse_us, double actual_pwm_hz) noexcept {
  const double ticks = std::round(pulse_us * actual_pwm_hz * 4096.0 / 1e6);
  return static_cast<std::uint16_t>(std::clamp(ticks, 0.0, 4095.0));
}
}  // namespace pca9685

namespace {

class LinuxI2cDevice final : public I2cDevice {
 public:
  LinuxI2cDevice(int fd, std::uint8_t address) : fd_(fd), address_(address) {}
  ~LinuxI2cDevice() override { ::close(fd_); }
  ErrorCode write(std::span<const std::uint8_t> bytes) noexcept override {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    return n == static_cast<ssize_t>(bytes.size()) ? ErrorCode::kOk : ErrorCode::kIo;
  }
  ErrorCode read_register(std::uint8_t reg, std::uint8_t& value) noexcept override {
    std::array<i2c_msg, 2> msgs{};
    msgs[0] = {address_, 0, 1, &reg};
    msgs[1] = {address_, I2C_M_RD, 1, &value};
    i2c_rdwr_ioctl_data data{msgs.data(), 2};
    return ::ioctl(fd_, I2C_RDWR, &data) == 2 ? ErrorCode::kOk : ErrorCode::kIo;
  }

 private:
  int fd_;
  std::uint8_t address_;
};

}  // namespace

Result<std::unique_ptr<I2cDevice>> open_linux_i2c(const std::string& bus_path, std::uint8_t address) {
  const int fd = ::open(bus_path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT) {
      return make_error(ErrorCode::kNotFound,
                        "servo: " + bus_path + " not found (is I2C enabled? dtparam=i2c_arm=on in config.txt)");
    }
    return make_error(ErrorCode::kIo, "servo: cannot open " + bus_path + ": " + std::strerror(err) +
                                          (err == EACCES ? " (add the user to group i2c)" : ""));
  }
  if (::ioctl(fd, I2C_SLAVE, static_cast<unsigned long>(address)) < 0) {
    const int err = errno;
    ::close(fd);
    return make_error(ErrorCode::kIo, "servo: " + bus_path + ": cannot select address 0x" + std::to_string(address) +
                                          ": " + std::strerror(err));
  }
  return std::unique_ptr<I2cDevice>(new LinuxI2cDevice(fd, address));
}

Result<std::unique_ptr<Pca9685Servo>> Pca9685Servo::create(Clock& clock, std::unique_ptr<I2cDevice> device,
                                                           Pca9685Options options) {
  if (!device) return make_error(ErrorCode::kInvalidArgument, "servo: PCA9685 needs an i2c device");
  if (options.channels < 1 || options.channels > 16) {
    return make_error(ErrorCode::kInvalidArgument,
                      "servo: pca9685.channels must be in [1, 16], got " + std::to_string(options.channels));
  }
  if (!(options.osc_hz >= 20e6 && options.osc_hz <= 30e6)) {
    return make_error(ErrorCode::kInvalidArgument, "servo: pca9685.osc_hz must be in [20000000, 30000000]");
  }
  if (!(options.pwm_hz >= 24.0 && options.pwm_hz <= 1526.0)) {
    return make_error(ErrorCode::kInvalidArgument, "servo: pca9685.pwm_hz must be in [24, 1526]");
  }
  return std::unique_ptr<Pca9685Servo>(new Pca9685Servo(clock, std::move(device), options));
}

Pca9685Servo::Pca9685Servo(Clock& clock, std::unique_ptr<I2cDevice> device, Pca9685Options options)
    : clock_(clock),
      device_(std::move(device)),
      options_(options),
      actual_hz_(pca9685::frequency_for(options.osc_hz, pca9685::prescale_for(options.osc_hz, options.pwm_hz))) {}

Pca9685Servo::~Pca9685Servo() { stop(); }

Status Pca9685Servo::start() {
  using namespace pca9685;
  auto w = [this](std::initializer_list<std::uint8_t> bytes) {
    return device_->write(std::span<const std::uint8_t>(bytes.begin(), bytes.size())) == ErrorCode::kOk;
  };
  std::uint8_t old_mode = 0;
  if (device_->read_register(kMode1, old_mode) != ErrorCode::kOk) {
    return make_error(ErrorCode::kIo, "servo: PCA9685 does not answer (read MODE1 failed; check wiring/address)");
  }
  const std::uint8_t awake = static_cast<std::uint8_t>(old_mode & ~(kRestart | kSleep));
  const std::uint8_t asleep = static_cast<std::uint8_t>(awake | kSleep);
  const std::uint8_t prescale = prescale_for(options_.osc_hz, options_.pwm_hz);
  const bool ok = w({kMode1, asleep}) && w({kPrescale, prescale}) && w({kMode1, awake});
  if (!ok) return make_error(ErrorCode::kIo, "servo: PCA9685 prescale write failed");
  // The oscillator needs 500 µs after leaving sleep; the datasheet's RESTART recipe waits 5 ms.
  clock_.sleep_until_us(clock_.now_us() + 5000);
  const bool ok2 = w({kMode1, static_cast<std::uint8_t>(awake | kRestart | kAutoIncrement)}) && w({kMode2, kOutDrv}) &&
                   w({kAllLedOnL, 0, 0, 0, kFullBit});
  if (!ok2) return make_error(ErrorCode::kIo, "servo: PCA9685 mode write failed");
  started_ = true;
  return {};
}

ErrorCode Pca9685Servo::write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept {
  using namespace pca9685;
  if (!started_) return ErrorCode::kIo;
  if (!pulses_valid(pulses_us, options_.channels)) return ErrorCode::kInvalidArgument;
  std::array<std::uint8_t, 1 + 4 * 16> buf{};
  buf[0] = kLed0OnL;
  for (std::size_t ch = 0; ch < options_.channels; ++ch) {
    std::uint8_t* p = &buf[1 + 4 * ch];
    // ON at tick 0, OFF after the pulse; pulse 0 uses the full-OFF bit so the line stays low.
    const std::uint16_t off = pulses_us[ch] == 0 ? 0 : ticks_for_pulse(pulses_us[ch], actual_hz_);
    p[0] = 0;
    p[1] = 0;
    p[2] = static_cast<std::uint8_t>(off & 0xFF);
    p[3] = pulses_us[ch] == 0 ? kFullBit : static_cast<std::uint8_t>((off >> 8) & 0x0F);
  }
  return device_->write(std::span<const std::uint8_t>(buf.data(), 1 + 4 * options_.channels));
}

void Pca9685Servo::stop() noexcept {
  using namespace pca9685;
  if (!started_) return;
  started_ = false;
  const std::array<std::uint8_t, 5> all_off{kAllLedOnL, 0, 0, 0, kFullBit};
  (void)device_->write(all_off);
  std::uint8_t mode = 0;
  if (device_->read_register(kMode1, mode) == ErrorCode::kOk) {
    const std::array<std::uint8_t, 2> sleep{kMode1, static_cast<std::uint8_t>((mode & ~kRestart) | kSleep)};
    (void)device_->write(sleep);
  }
}

}  // namespace grasp::hal
