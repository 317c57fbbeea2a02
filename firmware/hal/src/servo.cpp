#include "grasp/hal/servo.hpp"

#include "grasp/hal/camera.hpp"

namespace grasp::hal {

bool pulses_valid(std::span<const std::uint16_t> pulses_us, std::size_t channels) noexcept {
  if (pulses_us.size() != channels) return false;
  for (const std::uint16_t p : pulses_us) {
    if (p != 0 && (p < kMinPulseUs || p > kMaxPulseUs)) return false;
  }
  return true;
}

std::string_view to_string(PixelFormat format) noexcept {
  switch (format) {
    case PixelFormat::kRgb24:
      return "rgb24";
    case PixelFormat::kBgr24:
      return "bgr24";
    case PixelFormat::kYuv420:
      return "yuv420";
  }
  return "unknown";
}

bool parse_pixel_format(std::string_view text, PixelFormat& out) noexcept {
  if (text == "rgb24" || text == "rgb") {
    out = PixelFormat::kRgb24;
    return true;
  }
  if (text == "bgr24" || text == "bgr") {
    out = PixelFormat::kBgr24;
    return true;
  }
  if (text == "yuv420" || text == "i420") {
    out = PixelFormat::kYuv420;
    return true;
  }
  return false;
}

}  // namespace grasp::hal
