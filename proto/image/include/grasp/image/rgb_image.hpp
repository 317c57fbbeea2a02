#pragma once
// The one image type of GRASP, shared by the firmware (sim renders, replay frames) and the host
// (detector input, decoded link frames), plus a borrowed view that the encoders read.
//
// RgbImage owns 8-bit RGB pixels, interleaved, row-major, no row padding. It owns its buffer so a
// decoder or a renderer can reuse one image across frames: resize() keeps the capacity.
// ImageView borrows pixels in another layout (BGR, grey, BGRA, I420) with explicit row strides;
// building one never allocates, so the real-time encode path can wrap a camera buffer per frame.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace grasp::image {

struct RgbImage {
  static constexpr std::size_t kChannels = 3;

  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::uint8_t> pixels;  // width * height * 3 bytes: R G B R G B ...

  [[nodiscard]] std::size_t stride_bytes() const noexcept { return static_cast<std::size_t>(width) * kChannels; }
  [[nodiscard]] std::size_t byte_size() const noexcept { return stride_bytes() * height; }
  [[nodiscard]] bool valid() const noexcept { return width > 0 && height > 0 && pixels.size() == byte_size(); }
  // Sets the size; the pixel contents are unspecified afterwards (old bytes or zeros).
  void resize(std::uint32_t w, std::uint32_t h) {
    width = w;
    height = h;
    pixels.resize(byte_size());
  }
  // First byte (R) of pixel (u, v): column u, row v from the top-left.
  [[nodiscard]] const std::uint8_t* pixel(std::uint32_t u, std::uint32_t v) const noexcept {
    return pixels.data() + (static_cast<std::size_t>(v) * width + u) * kChannels;
  }
  [[nodiscard]] std::uint8_t* pixel(std::uint32_t u, std::uint32_t v) noexcept {
    return pixels.data() + (static_cast<std::size_t>(v) * width + u) * kChannels;
  }
};

enum class PixelLayout : std::uint8_t {
  kGray8,  // one byte per pixel
  kRgb8,   // R, G, B bytes
  kBgr8,   // B, G, R bytes (OpenCV's order, libcamera's RGB888)
  kBgra8,  // B, G, R, A bytes
  kI420,   // planar YUV 4:2:0: full-size Y plane, then half-width, half-height U and V planes
};
std::string_view to_string(PixelLayout layout) noexcept;
// Bytes per pixel of the packed layouts; 0 for the planar kI420.
std::uint32_t bytes_per_pixel(PixelLayout layout) noexcept;

// Borrowed pixels: valid as long as the memory it points at.
struct ImageView {
  PixelLayout layout = PixelLayout::kRgb8;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  // Packed layouts use plane 0 only; kI420 uses planes 0 (Y), 1 (U), 2 (V).
  std::array<const std::uint8_t*, 3> planes{};
  std::array<std::uint32_t, 3> strides_bytes{};  // row step of each plane

  // A packed layout; stride 0 means tightly packed rows (width * bytes per pixel).
  static ImageView packed(PixelLayout layout, const std::uint8_t* data, std::uint32_t width, std::uint32_t height,
                          std::uint32_t stride_bytes = 0) noexcept {
    ImageView v;
    v.layout = layout;
    v.width = width;
    v.height = height;
    v.planes = {data, nullptr, nullptr};
    v.strides_bytes = {stride_bytes != 0 ? stride_bytes : width * bytes_per_pixel(layout), 0, 0};
    return v;
  }
  static ImageView of(const RgbImage& image) noexcept {
    return packed(PixelLayout::kRgb8, image.pixels.data(), image.width, image.height);
  }
};

}  // namespace grasp::image
