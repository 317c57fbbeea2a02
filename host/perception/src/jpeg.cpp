#include "grasp/perception/jpeg.hpp"

#include <turbojpeg.h>

#include <string>
#include <utility>

namespace grasp::perception {

struct JpegDecoder::Handle {
  tjhandle tj = nullptr;
  ~Handle() {
    if (tj != nullptr) tjDestroy(tj);
  }
};

namespace {

// Walks the marker segments up to the first SOS to learn the frame type. TurboJPEG 2.1 has no
// scan limit (TJPARAM_SCANLIMIT is 3.0), so refusing multi-scan frames is our DoS guard.
Result<bool> is_progressive(std::span<const std::uint8_t> d) {
  if (d.size() < 4 || d[0] != 0xFF || d[1] != 0xD8) return make_error(ErrorCode::kBadMagic, "JPEG: missing SOI marker");
  std::size_t i = 2;
  while (i + 4 <= d.size()) {
    if (d[i] != 0xFF) return make_error(ErrorCode::kInvalidArgument, "JPEG: corrupt marker structure");
    const std::uint8_t m = d[i + 1];
    if (m == 0xFF) {
      ++i;
      continue;
    }  // fill byte
    if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) {
      i += 2;
      continue;
    }
    const std::size_t len = (static_cast<std::size_t>(d[i + 2]) << 8) | d[i + 3];
    if (len < 2) return make_error(ErrorCode::kInvalidArgument, "JPEG: corrupt segment length");
    // SOF markers: C0..CF except C4 (DHT), C8 (JPG), CC (DAC).
    if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      const bool multi_scan = (m == 0xC2 || m == 0xC6 || m == 0xCA || m == 0xCE);
      const bool arithmetic = m >= 0xC9;
      return multi_scan || arithmetic;
    }
    if (m == 0xDA || m == 0xD9) break;
    i += 2 + len;
  }
  return make_error(ErrorCode::kTruncated, "JPEG: no frame header (SOF) before the data");
}

}  // namespace

JpegDecoder::JpegDecoder(JpegLimits limits, std::unique_ptr<Handle> handle)
    : limits_(limits), handle_(std::move(handle)) {}
JpegDecoder::JpegDecoder(JpegDecoder&&) noexcept = default;
JpegDecoder& JpegDecoder::operator=(JpegDecoder&&) noexcept = default;
JpegDecoder::~JpegDecoder() = default;

Result<JpegDecoder> JpegDecoder::create(const JpegLimits& limits) {
  if (limits.max_width <= 0 || limits.max_height <= 0 || limits.max_pixels <= 0)
    return make_error(ErrorCode::kInvalidArgument, "JpegLimits: max_width, max_height and max_pixels must be > 0");
  auto h = std::make_unique<Handle>();
  h->tj = tjInitDecompress();
  if (h->tj == nullptr) return make_error(ErrorCode::kInternal, "tjInitDecompress failed");
  return JpegDecoder(limits, std::move(h));
}

Result<JpegInfo> JpegDecoder::inspect(std::span<const std::uint8_t> jpeg) {
  if (jpeg.empty()) return make_error(ErrorCode::kTruncated, "JPEG: empty input");
  if (jpeg.size() > limits_.max_bytes)
    return make_error(ErrorCode::kTooLarge, "JPEG: " + std::to_string(jpeg.size()) + " bytes exceeds max_bytes " +
                                                std::to_string(limits_.max_bytes));
  auto prog = is_progressive(jpeg);
  if (!prog) return prog.error();
  int w = 0, h = 0, subsamp = 0, colorspace = 0;
  if (tjDecompressHeader3(handle_->tj, jpeg.data(), static_cast<unsigned long>(jpeg.size()), &w, &h, &subsamp,
                          &colorspace) != 0)
    return make_error(ErrorCode::kInvalidArgument, std::string("JPEG header: ") + tjGetErrorStr2(handle_->tj));
  if (w <= 0 || h <= 0) return make_error(ErrorCode::kInvalidArgument, "JPEG header: zero width or height");
  if (w > limits_.max_width || h > limits_.max_height || static_cast<std::int64_t>(w) * h > limits_.max_pixels)
    return make_error(ErrorCode::kTooLarge, "JPEG: " + std::to_string(w) + "x" + std::to_string(h) +
                                                " exceeds the limit " + std::to_string(limits_.max_width) + "x" +
                                                std::to_string(limits_.max_height) + " / " +
                                                std::to_string(limits_.max_pixels) + " pixels");
  if (*prog && !limits_.allow_progressive)
    return make_error(ErrorCode::kUnsupported, "JPEG: progressive or arithmetic-coded frames are refused");
  return JpegInfo{w, h, *prog};
}

Status JpegDecoder::decode(std::span<const std::uint8_t> jpeg, RgbImage& out) {
  auto info = inspect(jpeg);
  if (!info) return info.error();
  out.resize(info->width, info->height);  // keeps capacity across same-size frames
  const int rc = tjDecompress2(handle_->tj, jpeg.data(), static_cast<unsigned long>(jpeg.size()), out.pixels.data(),
                               info->width, 0, info->height, TJPF_RGB, TJFLAG_STOPONWARNING);
  if (rc != 0) {
    const bool truncated = tjGetErrorCode(handle_->tj) == TJERR_WARNING;
    return make_error(truncated ? ErrorCode::kTruncated : ErrorCode::kInvalidArgument,
                      std::string("JPEG decode: ") + tjGetErrorStr2(handle_->tj));
  }
  return {};
}

Result<std::vector<std::uint8_t>> encode_jpeg(const RgbImage& image, int quality) {
  if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "encode_jpeg: invalid image");
  if (quality < 1 || quality > 100)
    return make_error(ErrorCode::kInvalidArgument, "encode_jpeg: quality must be in [1,100]");
  tjhandle tj = tjInitCompress();
  if (tj == nullptr) return make_error(ErrorCode::kInternal, "tjInitCompress failed");
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const int rc =
      tjCompress2(tj, image.pixels.data(), image.width, 0, image.height, TJPF_RGB, &buf, &size, TJSAMP_420, quality, 0);
  Result<std::vector<std::uint8_t>> res =
      make_error(ErrorCode::kInternal, std::string("JPEG encode: ") + tjGetErrorStr2(tj));
  if (rc == 0) res = std::vector<std::uint8_t>(buf, buf + size);
  tjFree(buf);
  tjDestroy(tj);
  return res;
}

}  // namespace grasp::perception
