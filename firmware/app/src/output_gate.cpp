#include "grasp/app/output_gate.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <thread>

namespace grasp::app {

ErrorCode OutputGate::write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept {
  int expected = kIdle;
  if (!state_.compare_exchange_strong(expected, kWriting, std::memory_order_acquire)) return ErrorCode::kIo;
  const ErrorCode rc = inner_.write_pulses_us(pulses_us);
  state_.store(kIdle, std::memory_order_release);
  return rc;
}

bool OutputGate::disable(std::int64_t wait_us) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::microseconds(wait_us);
  int expected = kIdle;
  while (!state_.compare_exchange_weak(expected, kDisabled, std::memory_order_acquire)) {
    if (expected == kDisabled) return true;
    expected = kIdle;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::array<std::uint16_t, 16> off{};  // 0 = no pulse
  const std::size_t n = std::min(off.size(), inner_.channel_count());
  (void)inner_.write_pulses_us(std::span<const std::uint16_t>(off.data(), n));
  return true;
}

}  // namespace grasp::app
