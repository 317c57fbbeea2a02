#pragma once
// JPEG -> RgbImage with libjpeg-turbo (TurboJPEG API).
//
// Untrusted input (frames arrive from the network): the header is read first with
// tjDecompressHeader3 and the declared size is checked against the limits BEFORE any pixel
// buffer is allocated; progressive/arithmetic JPEGs (multi-scan "scan bombs") are refused
// unless allowed; warnings such as "premature end of data" stop decoding, so a corrupt or
// truncated file is an error value, never a crash or a half-grey frame.
//
// Lifecycle: create() -> decode() per frame (reuses its handle and the output buffer's
// capacity) -> destroy. Not thread-safe: one decoder per thread.

#include <cstdint>
#include <memory>
#include <span>

#include "grasp/perception/image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::perception {

struct JpegLimits {
  int max_width = 4096;
  int max_height = 4096;
  std::int64_t max_pixels = 4096LL * 3072LL;  // w*h cap (12 MP)
  std::size_t max_bytes = 32U << 20;          // compressed size cap
  bool allow_progressive = false;             // camera streams are baseline
};

struct JpegInfo {
  int width = 0;
  int height = 0;
  bool progressive = false;
};

class JpegDecoder {
 public:
  static Result<JpegDecoder> create(const JpegLimits& limits = {});

  // Header only: size and progressive flag, validated against the limits.
  Result<JpegInfo> inspect(std::span<const std::uint8_t> jpeg);
  // Decodes into `out` (RGB8). On error `out` is left valid but its contents unspecified.
  Status decode(std::span<const std::uint8_t> jpeg, RgbImage& out);

  [[nodiscard]] const JpegLimits& limits() const noexcept { return limits_; }

  JpegDecoder(JpegDecoder&&) noexcept;
  JpegDecoder& operator=(JpegDecoder&&) noexcept;
  ~JpegDecoder();

 private:
  struct Handle;
  JpegDecoder(JpegLimits limits, std::unique_ptr<Handle> handle);
  JpegLimits limits_;
  std::unique_ptr<Handle> handle_;
};

// Encoder, for tests, benchmarks and the CLI's fixtures (quality 1..100).
Result<std::vector<std::uint8_t>> encode_jpeg(const RgbImage& image, int quality = 85);

}  // namespace grasp::perception
