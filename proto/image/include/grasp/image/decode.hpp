#pragma once
// Decoding bytes whose format is told by their signature, not by a file name.

#include <cstdint>
#include <span>
#include <string_view>

#include "grasp/image/limits.hpp"
#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::image {

enum class ImageFormat : std::uint8_t { kUnknown, kJpeg, kPng };
std::string_view to_string(ImageFormat format) noexcept;
// From the first bytes: the PNG signature, or a JPEG SOI marker followed by another marker.
ImageFormat sniff_format(std::span<const std::uint8_t> bytes) noexcept;

// JPEG or PNG to RGB8 in `out`, with the decoders' errors; kTruncated for no bytes and
// kUnsupported for any other format. A JPEG is decoded with a decoder made for this call.
Status decode_image(std::span<const std::uint8_t> bytes, const DecodeLimits& limits, RgbImage& out);

}  // namespace grasp::image
