#include "grasp/hal/sysfs_pwm.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace grasp::hal {

namespace fs = std::filesystem;

namespace {

std::string chip_dir(const SysfsPwmOptions& o, const SysfsPwmChannel& c) {
  return o.root + "/pwmchip" + std::to_string(c.chip);
}
std::string channel_dir(const SysfsPwmOptions& o, const SysfsPwmChannel& c) {
  return chip_dir(o, c) + "/pwm" + std::to_string(c.channel);
}

Status write_file(const std::string& path, const std::string& value) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) return make_error(ErrorCode::kIo, "servo: cannot open " + path + ": " + std::strerror(errno));
  const std::string line = value + "\n";
  const ssize_t n = ::write(fd, line.data(), line.size());
  const int err = errno;
  ::close(fd);
  if (n != static_cast<ssize_t>(line.size())) {
    return make_error(ErrorCode::kIo, "servo: writing '" + value + "' to " + path + " failed: " + std::strerror(err));
  }
  return {};
}

}  // namespace

Result<std::unique_ptr<SysfsPwmServo>> SysfsPwmServo::create(Clock& clock, SysfsPwmOptions options) {
  if (options.channels.empty()) return make_error(ErrorCode::kInvalidArgument, "servo: sysfs PWM needs channels");
  if (options.period_ns < 3'000'000 || options.period_ns > 100'000'000) {
    return make_error(ErrorCode::kInvalidArgument, "servo: sysfs_pwm.period_ns must be in [3000000, 100000000]");
  }
  for (const auto& c : options.channels) {
    const std::string dir = chip_dir(options, c);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      return make_error(ErrorCode::kNotFound, "servo: " + dir +
                                                  " not found (enable hardware PWM: dtoverlay=pwm-2chan,pin=12,func=4,"
                                                  "pin2=13,func2=4 in config.txt)");
    }
  }
  return std::unique_ptr<SysfsPwmServo>(new SysfsPwmServo(clock, std::move(options)));
}

SysfsPwmServo::~SysfsPwmServo() { stop(); }

Status SysfsPwmServo::start() {
  if (started_) return {};
  for (const auto& c : options_.channels) {
    const std::string dir = channel_dir(options_, c);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      if (Status s = write_file(chip_dir(options_, c) + "/export", std::to_string(c.channel)); !s) return s;
      // The kernel creates pwmM/ at once, but udev may still be fixing its permissions.
      const std::int64_t give_up = clock_.now_us() + options_.export_timeout_us;
      while (!fs::is_directory(dir, ec) && clock_.now_us() < give_up) clock_.sleep_until_us(clock_.now_us() + 10'000);
      if (!fs::is_directory(dir, ec)) {
        return make_error(ErrorCode::kTimeout,
                          "servo: exporting channel " + std::to_string(c.channel) + " did not create " + dir);
      }
    }
    // duty first: the kernel rejects a period shorter than the current duty.
    if (Status s = write_file(dir + "/duty_cycle", "0"); !s) return s;
    if (Status s = write_file(dir + "/period", std::to_string(options_.period_ns)); !s) return s;
    if (Status s = write_file(dir + "/enable", "1"); !s) return s;
    const std::string duty = dir + "/duty_cycle";
    const int fd = ::open(duty.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) return make_error(ErrorCode::kIo, "servo: cannot open " + duty + ": " + std::strerror(errno));
    duty_fds_.push_back(fd);
  }
  started_ = true;
  return {};
}

ErrorCode SysfsPwmServo::write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept {
  if (!started_) return ErrorCode::kIo;
  if (!pulses_valid(pulses_us, duty_fds_.size())) return ErrorCode::kInvalidArgument;
  ErrorCode result = ErrorCode::kOk;
  for (std::size_t i = 0; i < duty_fds_.size(); ++i) {
    char buf[24];
    auto [end, ec] = std::to_chars(buf, buf + sizeof(buf) - 1, static_cast<std::int64_t>(pulses_us[i]) * 1000);
    *end++ = '\n';
    const auto len = static_cast<std::size_t>(end - buf);
    if (::pwrite(duty_fds_[i], buf, len, 0) != static_cast<ssize_t>(len)) result = ErrorCode::kIo;
  }
  return result;
}

void SysfsPwmServo::stop() noexcept {
  if (!started_) return;
  started_ = false;
  for (std::size_t i = 0; i < duty_fds_.size(); ++i) {
    (void)::pwrite(duty_fds_[i], "0\n", 2, 0);
    ::close(duty_fds_[i]);
    const std::string enable = channel_dir(options_, options_.channels[i]) + "/enable";
    (void)write_file(enable, "0");
  }
  duty_fds_.clear();
}

}  // namespace grasp::hal
