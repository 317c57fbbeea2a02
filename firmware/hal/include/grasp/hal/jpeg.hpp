#pragma once
// JPEG encoding with libjpeg-turbo, from RGB/BGR or YUV420 frames.
//
// Lifecycle: create(quality) -> encode(frame) repeatedly -> destroy. The TurboJPEG handle and
// the output buffer are owned and reused: the buffer is sized with tjBufSize for the largest
// frame seen so far and compressed into with TJFLAG_NOREALLOC, so once the frame size is
// stable encode() allocates nothing. Not RT-safe (milliseconds of CPU); it runs on the
// capture/encode thread. Not thread-safe: one encoder per thread.

#include <cstdint>
#include <memory>
#include <span>

#include "grasp/hal/camera.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::hal {

class JpegEncoder {
 public:
  // quality in [1,100]; 80 is a good size/quality trade for the detector.
  static Result<std::unique_ptr<JpegEncoder>> create(int quality = 80);
  ~JpegEncoder();
  JpegEncoder(const JpegEncoder&) = delete;
  JpegEncoder& operator=(const JpegEncoder&) = delete;

  // The returned bytes live in the encoder's buffer: valid until the next encode() call.
  // Output chroma subsampling is 4:2:0.
  Result<std::span<const std::uint8_t>> encode(const FrameView& frame);
  Status set_quality(int quality);
  [[nodiscard]] int quality() const noexcept;

 private:
  struct Impl;
  explicit JpegEncoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp::hal
