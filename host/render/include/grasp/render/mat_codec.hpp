#pragma once
// cv::Mat over grasp::image's libpng / libjpeg-turbo codecs, for builds without OpenCV's
// imgcodecs: the arm64 grasp-host uses these for encode_png/read_image, because Debian's
// libopencv-imgcodecs pulls libgdal32, which is not Multi-Arch co-installable, so imgcodecs cannot
// be cross-installed next to the amd64 one. Native builds keep imgcodecs (more formats) and test
// these adapters directly.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grasp/image/limits.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::render::codec {

// What read_image accepts without imgcodecs: sides and pixels bounded from the file header before
// any pixel allocation, files up to 1 GiB, progressive JPEG allowed (local files, not network
// frames).
image::DecodeLimits file_limits() noexcept;

// 8-bit grey (CV_8UC1), BGR (CV_8UC3) or BGRA (CV_8UC4) to PNG bytes.
// Errors: kInvalidArgument for an empty image or another pixel type; kInternal from libpng.
Result<std::vector<std::uint8_t>> encode_png(const cv::Mat& image);

// PNG or JPEG bytes (told apart by their signature) to a BGR CV_8UC3 image, within
// file_limits(). `what` names the input in error messages (a path). Errors: kUnsupported for
// other formats, kTooLarge when the header's size exceeds the limits, kInvalidArgument for
// corrupt data, kTruncated for data that ends early.
Result<cv::Mat> decode_bgr(std::span<const std::uint8_t> bytes, const std::string& what);

}  // namespace grasp::render::codec
