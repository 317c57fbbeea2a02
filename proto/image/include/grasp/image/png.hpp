#pragma once
// PNG through libpng's simplified API, without OpenCV's imgcodecs (which the arm64 cross build
// cannot install, see cmake/GraspOpenCV.cmake).

#include <cstdint>
#include <span>
#include <vector>

#include "grasp/image/limits.hpp"
#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::image {

// kGray8, kRgb8, kBgr8 or kBgra8 pixels (any row stride) to PNG bytes, 8 bits per channel.
// Errors: kInvalidArgument for an empty view, kUnsupported for kI420, kInternal from libpng.
Result<std::vector<std::uint8_t>> encode_png(const ImageView& view);

// PNG bytes of any colour type and bit depth to RGB8 in `out` (resized; capacity reused). Grey
// is expanded to equal channels; alpha is composed over black (as a viewer with no page would
// show it). The header's size is checked against `limits` before `out` is touched
// (kTooLarge); corrupt or truncated data is kInvalidArgument.
Status decode_png(std::span<const std::uint8_t> png, const DecodeLimits& limits, RgbImage& out);

}  // namespace grasp::image
