#pragma once
// Bounds on what a decoder accepts. Every decoder in this library reads the image header first and
// checks the declared size against these limits BEFORE allocating the pixels, so a 60000x60000
// header in a 100-byte file costs nothing but an error value (kTooLarge).

#include <cstddef>
#include <cstdint>

#include "grasp/proto/result.hpp"

namespace grasp::image {

struct DecodeLimits {
  std::uint32_t max_width = 4096;
  std::uint32_t max_height = 4096;
  std::uint64_t max_pixels = 4096ULL * 3072ULL;  // width * height cap (12 MP)
  std::size_t max_bytes = 32U << 20;             // encoded size cap
  // JPEG only: progressive and arithmetic-coded frames have many scans, and TurboJPEG 2.1 has no
  // scan limit, so a small file can cost seconds ("scan bomb"). Camera streams are baseline.
  bool allow_progressive = false;

  // kInvalidArgument unless every bound is > 0.
  [[nodiscard]] Status validate() const;
  // kTooLarge naming `what` ("JPEG", "PNG"), the size and the limit when width x height is outside
  // the limits; kInvalidArgument when either is 0.
  [[nodiscard]] Status check(const char* what, std::uint64_t width, std::uint64_t height) const;
};

}  // namespace grasp::image
