#include "grasp/perception/gdino_image.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace grasp::perception {

ImageSize gdino_resize_size(ImageSize image, int short_side, int max_side) {
  const int w = image.width, h = image.height;
  int size = short_side;
  if (max_side > 0) {
    const double min_original = std::min(w, h);
    const double max_original = std::max(w, h);
    // Python's round() is half to even; std::nearbyint in the default rounding mode is too.
    if (max_original / min_original * size > max_side)
      size = static_cast<int>(std::nearbyint(max_side * min_original / max_original));
  }
  if ((w <= h && w == size) || (h <= w && h == size)) return image;
  // int(size * h / w): an exact integer product, one correctly rounded division, truncated.
  if (w < h) return {size, static_cast<int>(static_cast<double>(std::int64_t{size} * h) / w)};
  return {static_cast<int>(static_cast<double>(std::int64_t{size} * w) / h), size};
}

Result<GdinoInputLayout> gdino_input_layout(ImageSize image, ImageSize canvas, int short_side, int max_side) {
  if (image.width <= 0 || image.height <= 0)
    return make_error(ErrorCode::kInvalidArgument,
                      "gdino: empty image " + std::to_string(image.width) + "x" + std::to_string(image.height));
  if (canvas.width <= 0 || canvas.height <= 0 || short_side <= 0)
    return make_error(ErrorCode::kInvalidArgument, "gdino: canvas and resize sizes must be positive");
  GdinoInputLayout l;
  l.canvas = canvas;
  l.resized = gdino_resize_size(image, short_side, max_side);
  if (l.resized.width > canvas.width || l.resized.height > canvas.height) {
    const double s = std::min(static_cast<double>(canvas.width) / l.resized.width,
                              static_cast<double>(canvas.height) / l.resized.height);
    l.resized = {std::clamp(static_cast<int>(std::floor(l.resized.width * s)), 1, canvas.width),
                 std::clamp(static_cast<int>(std::floor(l.resized.height * s)), 1, canvas.height)};
    l.shrunk_to_fit = true;
  }
  return l;
}

Status gdino_fill_input(const image::RgbImage& image, const GdinoInputLayout& layout, GdinoImageInput& out) {
  if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "gdino: image is not valid RGB8");
  const int W = layout.canvas.width, H = layout.canvas.height;
  const int rw = layout.resized.width, rh = layout.resized.height;
  if (rw < 1 || rh < 1 || rw > W || rh > H)
    return make_error(ErrorCode::kInvalidArgument, "gdino: resized frame does not fit the canvas");
  const cv::Mat src(static_cast<int>(image.height), static_cast<int>(image.width), CV_8UC3,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  // Never alias the caller's pixels: the scratch is our own buffer.
  out.resized_rgb.resize(static_cast<std::size_t>(rw) * rh * 3);
  cv::Mat resized(rh, rw, CV_8UC3, out.resized_rgb.data());
  if (rw == src.cols && rh == src.rows) {
    src.copyTo(resized);
  } else {
    const bool shrinking = static_cast<double>(rw) * rh < static_cast<double>(src.cols) * src.rows;
    cv::resize(src, resized, {rw, rh}, 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  static constexpr float kMean[3] = {0.485F, 0.456F, 0.406F};
  static constexpr float kStd[3] = {0.229F, 0.224F, 0.225F};
  const std::size_t plane = static_cast<std::size_t>(W) * H;
  out.chw.assign(plane * 3, 0.0F);
  out.mask.assign(plane, 1);
  for (int c = 0; c < 3; ++c) {
    const float scale = 1.0F / (255.0F * kStd[c]);
    const float offset = -kMean[c] / kStd[c];
    float* dst = out.chw.data() + static_cast<std::size_t>(c) * plane;
    for (int y = 0; y < rh; ++y) {
      const std::uint8_t* px = resized.ptr<std::uint8_t>(y);
      float* row = dst + static_cast<std::size_t>(y) * W;
      for (int x = 0; x < rw; ++x) row[x] = px[3 * x + c] * scale + offset;
    }
  }
  for (int y = 0; y < rh; ++y) std::fill_n(out.mask.begin() + static_cast<std::ptrdiff_t>(y) * W, rw, 0);
  return {};
}

}  // namespace grasp::perception
