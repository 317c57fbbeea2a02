#pragma once
// Servo output: pulse widths in µs, one per channel, at the 50 Hz servo frame rate.
//
// Lifecycle: create() (backend-specific, opens the device, not RT) -> start() (not RT: configures
// the device, may spawn the backend's own RT thread) -> write_pulses_us() at the loop rate (RT-safe:
// no allocation, no locks; a bus backend blocks only for its bounded bus transfer) -> stop()
// (not RT: outputs go idle -- no pulses -- and threads are joined). The destructor calls stop().
//
// Pulse values: 0 means "no pulse" (line held low, the servo goes limp); otherwise
// kMinPulseUs..kMaxPulseUs. A write with the wrong channel count or an out-of-range value is
// rejected whole (kInvalidArgument) and the previous pulses stay in force.

#include <cstddef>
#include <cstdint>
#include <span>

#include "grasp/proto/result.hpp"

namespace grasp::hal {

inline constexpr std::uint16_t kMinPulseUs = 500;
inline constexpr std::uint16_t kMaxPulseUs = 2500;
inline constexpr std::int64_t kServoFramePeriodUs = 20'000;  // 50 Hz

// True when `pulses_us` is acceptable for a device with `channels` channels.
[[nodiscard]] bool pulses_valid(std::span<const std::uint16_t> pulses_us, std::size_t channels) noexcept;

class ServoOutput {
 public:
  virtual ~ServoOutput() = default;
  [[nodiscard]] virtual std::size_t channel_count() const noexcept = 0;
  virtual Status start() = 0;
  // RT-safe. Returns ErrorCode::kOk, kInvalidArgument (rejected) or kIo (device write failed).
  // An error code rather than Status so the failure path allocates nothing either.
  virtual ErrorCode write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept = 0;
  virtual void stop() noexcept = 0;
};

}  // namespace grasp::hal
