#pragma once
// Image files: the one part of grasp_image that does I/O, kept apart so the codecs above stay
// bytes-in, bytes-out. Errors name the path: "<path>: cannot open" (kNotFound),
// "<path>: <the codec's message>" (the codec's code), kIo for failed reads and writes.

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "grasp/image/limits.hpp"
#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::image {

// The whole file; kTooLarge (before reading) when it is larger than max_bytes.
Result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& file, std::size_t max_bytes);
Status write_file(const std::filesystem::path& file, std::span<const std::uint8_t> bytes);

// A JPEG or PNG file (told by its signature) to RGB8, bounded by `limits` (max_bytes bounds the
// file size). The first form reuses `out`'s capacity.
Status read_image_file(const std::filesystem::path& file, const DecodeLimits& limits, RgbImage& out);
Result<RgbImage> read_image_file(const std::filesystem::path& file, const DecodeLimits& limits);

// encode_png() then write_file().
Status write_png_file(const std::filesystem::path& file, const ImageView& view);

}  // namespace grasp::image
