#include "grasp/image/decode.hpp"

#include <cstring>

#include "grasp/image/jpeg.hpp"
#include "grasp/image/png.hpp"

namespace grasp::image {

std::string_view to_string(ImageFormat format) noexcept {
  switch (format) {
    case ImageFormat::kJpeg:
      return "jpeg";
    case ImageFormat::kPng:
      return "png";
    case ImageFormat::kUnknown:
      break;
  }
  return "unknown";
}

ImageFormat sniff_format(std::span<const std::uint8_t> b) noexcept {
  static constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= sizeof kPngSignature && std::memcmp(b.data(), kPngSignature, sizeof kPngSignature) == 0) {
    return ImageFormat::kPng;
  }
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return ImageFormat::kJpeg;
  return ImageFormat::kUnknown;
}

Status decode_image(std::span<const std::uint8_t> bytes, const DecodeLimits& limits, RgbImage& out) {
  if (bytes.empty()) return make_error(ErrorCode::kTruncated, "image: empty input");
  switch (sniff_format(bytes)) {
    case ImageFormat::kPng:
      return decode_png(bytes, limits, out);
    case ImageFormat::kJpeg: {
      auto dec = JpegDecoder::create(limits);
      if (!dec) return dec.error();
      return dec->decode(bytes, out);
    }
    case ImageFormat::kUnknown:
      break;
  }
  return make_error(ErrorCode::kUnsupported, "image: neither PNG nor JPEG (only those two are read)");
}

}  // namespace grasp::image
