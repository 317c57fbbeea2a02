#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "grasp/hal/servo.hpp"

namespace grasp::app::testing {

// Records the last pulses in a fixed array (no allocation, so it can sit in the RT path).
class FakeServo final : public hal::ServoOutput {
 public:
  explicit FakeServo(std::size_t channels) : channels_(channels) {}
  [[nodiscard]] std::size_t channel_count() const noexcept override { return channels_; }
  Status start() override { return {}; }
  ErrorCode write_pulses_us(std::span<const std::uint16_t> p) noexcept override {
    ++writes;
    if (fail) return ErrorCode::kIo;
    if (!hal::pulses_valid(p, channels_)) return ErrorCode::kInvalidArgument;
    for (std::size_t i = 0; i < p.size(); ++i) last[i] = p[i];
    return ErrorCode::kOk;
  }
  void stop() noexcept override {}
  std::array<std::uint16_t, 16> last{};
  std::uint64_t writes = 0;
  bool fail = false;

 private:
  std::size_t channels_;
};

}  // namespace grasp::app::testing
