#pragma once
// JPEG with libjpeg-turbo (TurboJPEG API): a hardened decoder for untrusted input and an encoder
// that reuses its handle and output buffer.
//
// Decoder: frames arrive from the network, so the header is read first with tjDecompressHeader3
// and the declared size is checked against DecodeLimits BEFORE any pixel buffer is allocated;
// progressive/arithmetic frames are refused unless allowed; warnings stop decoding, so a corrupt
// or truncated file is an error value, never a crash or a half-grey frame.
// Lifecycle: create() -> decode() per frame (reuses its handle and the output image's capacity)
// -> destroy.
//
// Encoder: create(quality) -> encode(view) per frame -> destroy. The output buffer is sized with
// tjBufSize for the largest frame seen so far and compressed into with TJFLAG_NOREALLOC, so once
// the frame size is stable encode() allocates nothing. Not RT-safe (milliseconds of CPU): it runs
// on a capture/encode thread. Output chroma subsampling is 4:2:0.
//
// Neither is thread-safe: one decoder and one encoder per thread.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "grasp/image/limits.hpp"
#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::image {

struct JpegInfo {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  bool progressive = false;  // or arithmetic-coded: more than one scan
};

class JpegDecoder {
 public:
  // kInvalidArgument when a limit is 0; kInternal when TurboJPEG cannot start.
  static Result<JpegDecoder> create(const DecodeLimits& limits = {});

  // Header only: size and frame type, validated against the limits. Errors: kTruncated (empty or
  // no frame header), kTooLarge (bytes or dimensions), kBadMagic (no SOI marker), kUnsupported
  // (progressive when not allowed), kInvalidArgument (a corrupt header).
  Result<JpegInfo> inspect(std::span<const std::uint8_t> jpeg);
  // Decodes into `out` (resized; its capacity is reused). inspect()'s errors, then kTruncated
  // when the data ends early and kInvalidArgument when it is corrupt. On error `out` is left
  // valid but its contents unspecified; a size error leaves it untouched.
  Status decode(std::span<const std::uint8_t> jpeg, RgbImage& out);

  [[nodiscard]] const DecodeLimits& limits() const noexcept { return limits_; }

  JpegDecoder(JpegDecoder&&) noexcept;
  JpegDecoder& operator=(JpegDecoder&&) noexcept;
  ~JpegDecoder();

 private:
  struct Handle;
  JpegDecoder(DecodeLimits limits, std::unique_ptr<Handle> handle);
  DecodeLimits limits_;
  std::unique_ptr<Handle> handle_;
};

class JpegEncoder {
 public:
  // quality in [1, 100]; 80 is a good size/quality trade for the detector.
  static Result<std::unique_ptr<JpegEncoder>> create(int quality = 80);
  ~JpegEncoder();
  JpegEncoder(const JpegEncoder&) = delete;
  JpegEncoder& operator=(const JpegEncoder&) = delete;

  // kRgb8, kBgr8 or kI420 pixels. The returned bytes live in the encoder's buffer: valid until
  // the next encode() call. Errors: kInvalidArgument (empty view, missing chroma planes),
  // kUnsupported (another layout), kInternal (TurboJPEG).
  Result<std::span<const std::uint8_t>> encode(const ImageView& view);
  Status set_quality(int quality);
  [[nodiscard]] int quality() const noexcept;

 private:
  struct Impl;
  explicit JpegEncoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One-shot encode into a new vector, for tests, tools and fixtures (quality 1..100).
Result<std::vector<std::uint8_t>> encode_jpeg(const RgbImage& image, int quality = 85);

}  // namespace grasp::image
