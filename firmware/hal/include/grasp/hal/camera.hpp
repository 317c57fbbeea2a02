#pragma once
// Camera: a source of borrowed frames.
//
// Lifecycle: create() (backend-specific; opens/acquires the device) -> configure(requested)
// (returns the configuration actually applied, which may differ in size) -> start() ->
// next_frame(timeout) / release(frame) repeatedly -> stop(). configure() may be called again
// after stop(). The destructor stops the camera.
//
// Threading: one consumer thread (the capture/encode thread) calls next_frame/release; none of
// these methods is RT-safe and the RT loop never calls them. A FrameView borrows backend memory:
// it stays valid until release(frame) or stop(). Hold at most a few frames (the backend's buffer
// count); a backend with no free buffer drops new frames and counts them.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::hal {

enum class PixelFormat : std::uint8_t {
  kRgb24,   // packed R,G,B bytes
  kBgr24,   // packed B,G,R bytes (libcamera's RGB888 is BGR in memory)
  kYuv420,  // I420: full-size Y plane, then quarter-size U and V planes
};
std::string_view to_string(PixelFormat format) noexcept;
bool parse_pixel_format(std::string_view text, PixelFormat& out) noexcept;

struct CameraConfig {
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  PixelFormat format = PixelFormat::kYuv420;
  double fps = 30.0;
};

struct FrameView {
  PixelFormat format = PixelFormat::kRgb24;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  // Packed formats use plane 0 only. kYuv420 uses planes 0 (Y), 1 (U), 2 (V).
  std::array<const std::uint8_t*, 3> planes{};
  std::array<std::uint32_t, 3> strides_bytes{};
  std::int64_t capture_time_us = 0;  // CLOCK_MONOTONIC (or the injected Clock) at exposure
  std::uint64_t sequence = 0;        // increments per delivered frame; gaps mean drops
  std::uint32_t slot = 0;            // backend's buffer index, used by release()
};

// The frame as the image codecs see it (grasp::image::JpegEncoder::encode). Never allocates.
inline image::ImageView image_view(const FrameView& frame) noexcept {
  image::ImageView v;
  switch (frame.format) {
    case PixelFormat::kRgb24:
      v.layout = image::PixelLayout::kRgb8;
      break;
    case PixelFormat::kBgr24:
      v.layout = image::PixelLayout::kBgr8;
      break;
    case PixelFormat::kYuv420:
      v.layout = image::PixelLayout::kI420;
      break;
  }
  v.width = frame.width;
  v.height = frame.height;
  v.planes = frame.planes;
  v.strides_bytes = frame.strides_bytes;
  return v;
}

class Camera {
 public:
  virtual ~Camera() = default;
  virtual Result<CameraConfig> configure(const CameraConfig& requested) = 0;
  virtual Status start() = 0;
  // Waits up to timeout_us for the next frame. kTimeout when none arrived.
  virtual Result<FrameView> next_frame(std::int64_t timeout_us) = 0;
  virtual void release(const FrameView& frame) noexcept = 0;
  virtual void stop() noexcept = 0;
  // Which device this is, for reports ("id '/base/...' (model 'imx219', location external)");
  // empty when the backend has nothing to add to its configuration.
  [[nodiscard]] virtual std::string device() const { return {}; }
};

}  // namespace grasp::hal
