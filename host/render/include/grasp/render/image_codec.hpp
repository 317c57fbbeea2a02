#pragma once
// Image file codecs without OpenCV's imgcodecs: PNG through libpng's simplified API and JPEG
// through libjpeg-turbo. The arm64 build of grasp-host uses these for encode_png/read_image,
// because Debian's libopencv-imgcodecs pulls libgdal32, which is not Multi-Arch co-installable,
// so imgcodecs cannot be cross-installed next to the amd64 one. Native builds keep imgcodecs
// (more formats) and test these codecs directly.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grasp/proto/result.hpp"

namespace grasp::render::codec {

// Largest accepted side in pixels, checked from the file header before any pixel allocation.
inline constexpr int kMaxDecodeSide = 16384;
// Largest accepted decoded size in pixels (w*h), so a 16384x16384 header cannot claim 768 MB.
inline constexpr std::int64_t kMaxDecodePixels = 64LL * 1024 * 1024;

// 8-bit grey (CV_8UC1), BGR (CV_8UC3) or BGRA (CV_8UC4) to PNG bytes.
// Errors: kInvalidArgument for an empty image or another pixel type; kInternal from libpng.
Result<std::vector<std::uint8_t>> encode_png(const cv::Mat& image);

// PNG or JPEG bytes (told apart by their signature) to a BGR CV_8UC3 image.
// `what` names the input in error messages (a path). Errors: kUnsupported for other formats,
// kTooLarge when the header's size exceeds the limits above, kInvalidArgument for corrupt data.
Result<cv::Mat> decode_bgr(std::span<const std::uint8_t> bytes, const std::string& what);

}  // namespace grasp::render::codec
