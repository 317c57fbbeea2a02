#include <string>

#include "grasp/image/limits.hpp"
#include "grasp/image/rgb_image.hpp"

namespace grasp::image {

std::string_view to_string(PixelLayout layout) noexcept {
  switch (layout) {
    case PixelLayout::kGray8:
      return "gray8";
    case PixelLayout::kRgb8:
      return "rgb8";
    case PixelLayout::kBgr8:
      return "bgr8";
    case PixelLayout::kBgra8:
      return "bgra8";
    case PixelLayout::kI420:
      return "i420";
  }
  return "unknown";
}

std::uint32_t bytes_per_pixel(PixelLayout layout) noexcept {
  switch (layout) {
    case PixelLayout::kGray8:
      return 1;
    case PixelLayout::kRgb8:
    case PixelLayout::kBgr8:
      return 3;
    case PixelLayout::kBgra8:
      return 4;
    case PixelLayout::kI420:
      return 0;
  }
  return 0;
}

Status DecodeLimits::validate() const {
  if (max_width == 0 || max_height == 0 || max_pixels == 0 || max_bytes == 0) {
    return make_error(ErrorCode::kInvalidArgument,
                      "DecodeLimits: max_width, max_height, max_pixels and max_bytes must be > 0");
  }
  return {};
}

Status DecodeLimits::check(const char* what, std::uint64_t width, std::uint64_t height) const {
  if (width == 0 || height == 0) {
    return make_error(ErrorCode::kInvalidArgument, std::string(what) + ": header has a zero width or height");
  }
  if (width > max_width || height > max_height || width * height > max_pixels) {
    return make_error(ErrorCode::kTooLarge, std::string(what) + ": " + std::to_string(width) + "x" +
                                                std::to_string(height) + " exceeds the limit " +
                                                std::to_string(max_width) + "x" + std::to_string(max_height) + " / " +
                                                std::to_string(max_pixels) + " pixels");
  }
  return {};
}

}  // namespace grasp::image
