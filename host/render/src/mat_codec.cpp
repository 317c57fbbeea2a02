#include "grasp/render/mat_codec.hpp"

#include <opencv2/imgproc.hpp>

#include "grasp/image/decode.hpp"
#include "grasp/image/png.hpp"

namespace grasp::render::codec {

image::DecodeLimits file_limits() noexcept {
  image::DecodeLimits l;
  l.max_width = 16384;
  l.max_height = 16384;
  l.max_pixels = 64ULL * 1024 * 1024;  // so a 16384x16384 header cannot claim 768 MB
  l.max_bytes = std::size_t{1} << 30;
  l.allow_progressive = true;
  return l;
}

Result<std::vector<std::uint8_t>> encode_png(const cv::Mat& image) {
  if (image.empty()) return make_error(ErrorCode::kInvalidArgument, "encode_png: empty image");
  image::PixelLayout layout = image::PixelLayout::kBgr8;
  switch (image.type()) {
    case CV_8UC1:
      layout = image::PixelLayout::kGray8;
      break;
    case CV_8UC3:
      layout = image::PixelLayout::kBgr8;
      break;
    case CV_8UC4:
      layout = image::PixelLayout::kBgra8;
      break;
    default:
      return make_error(
          ErrorCode::kInvalidArgument,
          "encode_png: pixel type must be 8-bit grey, BGR or BGRA, got OpenCV type " + std::to_string(image.type()));
  }
  auto png = image::encode_png(image::ImageView::packed(layout, image.data, static_cast<std::uint32_t>(image.cols),
                                                        static_cast<std::uint32_t>(image.rows),
                                                        static_cast<std::uint32_t>(image.step)));
  if (!png) return make_error(png.error().code, "encode_png: " + png.error().message);
  return png;
}

Result<cv::Mat> decode_bgr(std::span<const std::uint8_t> bytes, const std::string& what) {
  image::RgbImage rgb;
  if (auto st = image::decode_image(bytes, file_limits(), rgb); !st) {
    return make_error(st.error().code, what + ": " + st.error().message);
  }
  const cv::Mat view(static_cast<int>(rgb.height), static_cast<int>(rgb.width), CV_8UC3, rgb.pixels.data());
  cv::Mat bgr;
  cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace grasp::render::codec
