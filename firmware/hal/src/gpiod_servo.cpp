// libgpiod v1.6 (C API) lines for SoftPwmServo.
#include "grasp/hal/gpiod_servo.hpp"

#include <gpiod.h>

#include <cerrno>
#include <cstring>

namespace grasp::hal {

namespace {

struct ChipHandle {
  gpiod_chip* chip;
  ~ChipHandle() { gpiod_chip_close(chip); }
};

class GpiodLine final : public GpioLine {
 public:
  GpiodLine(std::shared_ptr<ChipHandle> chip, gpiod_line* line) : chip_(std::move(chip)), line_(line) {}
  ~GpiodLine() override {
    (void)gpiod_line_set_value(line_, 0);
    gpiod_line_release(line_);
  }
  ErrorCode set(bool high) noexcept override {
    return gpiod_line_set_value(line_, high ? 1 : 0) == 0 ? ErrorCode::kOk : ErrorCode::kIo;
  }

 private:
  std::shared_ptr<ChipHandle> chip_;  // lines keep the chip open
  gpiod_line* line_;
};

std::string device_path(const std::string& chip) { return chip.rfind("/dev/", 0) == 0 ? chip : "/dev/" + chip; }

}  // namespace

Result<std::vector<std::unique_ptr<GpioLine>>> open_gpiod_lines(const std::string& chip_name,
                                                                const std::vector<unsigned>& offsets) {
  const std::string path = device_path(chip_name);
  gpiod_chip* chip = gpiod_chip_open(path.c_str());
  if (!chip) {
    const int err = errno;
    if (err == ENOENT) {
      return make_error(ErrorCode::kNotFound,
                        "servo: " + path + " not found (a Pi 4 has gpiochip0 [pinctrl-bcm2711]; see gpiodetect)");
    }
    return make_error(ErrorCode::kIo, "servo: cannot open " + path + ": " + std::strerror(err) +
                                          (err == EACCES ? " (add the user to group gpio)" : ""));
  }
  auto handle = std::make_shared<ChipHandle>(ChipHandle{chip});
  std::vector<std::unique_ptr<GpioLine>> lines;
  const unsigned n_lines = gpiod_chip_num_lines(chip);
  for (const unsigned off : offsets) {
    if (off >= n_lines) {
      return make_error(ErrorCode::kInvalidArgument, "servo: " + path + " has " + std::to_string(n_lines) +
                                                         " lines, line " + std::to_string(off) + " does not exist");
    }
    gpiod_line* line = gpiod_chip_get_line(chip, off);
    if (!line || gpiod_line_request_output(line, "grasp-fw", 0) != 0) {
      return make_error(ErrorCode::kIo, "servo: cannot request " + path + " line " + std::to_string(off) +
                                            " as output: " + std::strerror(errno) + " (in use? see gpioinfo)");
    }
    lines.push_back(std::make_unique<GpiodLine>(handle, line));
  }
  return lines;
}

Result<std::unique_ptr<ServoOutput>> create_gpiod_servo(Clock& clock, const GpiodServoOptions& options) {
  auto lines = open_gpiod_lines(options.chip, options.line_offsets);
  if (!lines) return lines.error();
  auto servo = SoftPwmServo::create(clock, std::move(*lines), options.pwm);
  if (!servo) return servo.error();
  return std::unique_ptr<ServoOutput>(std::move(*servo));
}

}  // namespace grasp::hal
