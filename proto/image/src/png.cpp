#include "grasp/image/png.hpp"

#include <png.h>

#include <cstdint>
#include <string>

namespace grasp::image {
namespace {

// png_image owns libpng state between begin_read and finish_read (and after a failed write);
// free it on every path. png_image_free is a no-op once the state is gone.
struct PngImageGuard {
  png_image* image;
  ~PngImageGuard() { png_image_free(image); }
};

}  // namespace

Result<std::vector<std::uint8_t>> encode_png(const ImageView& view) {
  if (view.width == 0 || view.height == 0 || view.planes[0] == nullptr) {
    return make_error(ErrorCode::kInvalidArgument, "PNG: empty image");
  }
  png_uint_32 format = 0;
  switch (view.layout) {
    case PixelLayout::kGray8:
      format = PNG_FORMAT_GRAY;
      break;
    case PixelLayout::kRgb8:
      format = PNG_FORMAT_RGB;
      break;
    case PixelLayout::kBgr8:
      format = PNG_FORMAT_BGR;
      break;
    case PixelLayout::kBgra8:
      format = PNG_FORMAT_BGRA;
      break;
    case PixelLayout::kI420:
      return make_error(ErrorCode::kUnsupported, "PNG: encodes gray8, rgb8, bgr8 or bgra8 pixels, got i420");
  }
  png_image desc{};
  desc.version = PNG_IMAGE_VERSION;
  desc.width = view.width;
  desc.height = view.height;
  desc.format = format;
  PngImageGuard guard{&desc};
  // The simplified API's row stride counts components, which are bytes at 8 bits per channel.
  if (view.strides_bytes[0] < static_cast<std::uint64_t>(view.width) * bytes_per_pixel(view.layout) ||
      view.strides_bytes[0] > INT32_MAX) {
    return make_error(ErrorCode::kInvalidArgument, "PNG: row stride " + std::to_string(view.strides_bytes[0]) +
                                                       " is outside [width * bytes per pixel, 2^31)");
  }
  const auto stride = static_cast<png_int_32>(view.strides_bytes[0]);
  // Two passes: the first sizes the buffer, the second writes it.
  png_alloc_size_t size = 0;
  if (png_image_write_to_memory(&desc, nullptr, &size, 0, view.planes[0], stride, nullptr) == 0) {
    return make_error(ErrorCode::kInternal, std::string("PNG: libpng: ") + desc.message);
  }
  std::vector<std::uint8_t> out(size);
  if (png_image_write_to_memory(&desc, out.data(), &size, 0, view.planes[0], stride, nullptr) == 0) {
    return make_error(ErrorCode::kInternal, std::string("PNG: libpng: ") + desc.message);
  }
  out.resize(size);
  return out;
}

Status decode_png(std::span<const std::uint8_t> png, const DecodeLimits& limits, RgbImage& out) {
  if (png.empty()) return make_error(ErrorCode::kTruncated, "PNG: empty input");
  if (png.size() > limits.max_bytes) {
    return make_error(ErrorCode::kTooLarge, "PNG: " + std::to_string(png.size()) + " bytes exceeds max_bytes " +
                                                std::to_string(limits.max_bytes));
  }
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  PngImageGuard guard{&image};
  if (png_image_begin_read_from_memory(&image, png.data(), png.size()) == 0) {
    return make_error(ErrorCode::kInvalidArgument, std::string("PNG: corrupt header: ") + image.message);
  }
  if (auto st = limits.check("PNG", image.width, image.height); !st) return st.error();
  image.format = PNG_FORMAT_RGB;
  out.resize(image.width, image.height);
  // An explicit background: with none, libpng composes onto whatever the reused buffer holds.
  const png_color black{0, 0, 0};
  if (png_image_finish_read(&image, &black, out.pixels.data(), 0, nullptr) == 0) {
    return make_error(ErrorCode::kInvalidArgument, std::string("PNG: corrupt data: ") + image.message);
  }
  return {};
}

}  // namespace grasp::image
