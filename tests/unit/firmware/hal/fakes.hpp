#pragma once
// Test doubles for the hal register/line interfaces: they record what the backend did.
#include <cstdint>
#include <map>
#include <vector>

#include "grasp/hal/clock.hpp"
#include "grasp/hal/pca9685.hpp"
#include "grasp/hal/soft_pwm.hpp"

namespace grasp::hal::testing {

struct Edge {
  std::int64_t t_us;
  bool high;
  friend bool operator==(const Edge&, const Edge&) = default;
};

class RecordingLine final : public GpioLine {
 public:
  RecordingLine(Clock& clock, std::vector<Edge>& log) : clock_(clock), log_(log) {}
  ErrorCode set(bool high) noexcept override {
    log_.push_back({clock_.now_us(), high});
    level_ = high;
    return ErrorCode::kOk;
  }
  bool level_ = false;

 private:
  Clock& clock_;
  std::vector<Edge>& log_;
};

struct I2cWrite {
  std::int64_t t_us;
  std::vector<std::uint8_t> bytes;
};

class RecordingI2c final : public I2cDevice {
 public:
  explicit RecordingI2c(Clock& clock) : clock_(clock) {}
  ErrorCode write(std::span<const std::uint8_t> bytes) noexcept override {
    if (fail_writes) return ErrorCode::kIo;
    writes.push_back({clock_.now_us(), {bytes.begin(), bytes.end()}});
    // Model the chip's register file for read-back (auto-increment from bytes[0]).
    for (std::size_t i = 1; i < bytes.size(); ++i) regs[static_cast<std::uint8_t>(bytes[0] + i - 1)] = bytes[i];
    return ErrorCode::kOk;
  }
  ErrorCode read_register(std::uint8_t reg, std::uint8_t& value) noexcept override {
    if (fail_reads) return ErrorCode::kIo;
    value = regs.count(reg) ? regs[reg] : 0;
    return ErrorCode::kOk;
  }
  std::vector<I2cWrite> writes;
  std::map<std::uint8_t, std::uint8_t> regs{{0x00, 0x11}};  // power-on MODE1: SLEEP | ALLCALL
  bool fail_writes = false;
  bool fail_reads = false;

 private:
  Clock& clock_;
};

}  // namespace grasp::hal::testing
