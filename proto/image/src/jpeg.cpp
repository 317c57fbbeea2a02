#include "grasp/image/jpeg.hpp"

#include <turbojpeg.h>

#include <array>
#include <climits>
#include <string>
#include <utility>

namespace grasp::image {

// ---------------------------------------------------------------------------------------------
// Decoder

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
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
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

JpegDecoder::JpegDecoder(DecodeLimits limits, std::unique_ptr<Handle> handle)
    : limits_(limits), handle_(std::move(handle)) {}
JpegDecoder::JpegDecoder(JpegDecoder&&) noexcept = default;
JpegDecoder& JpegDecoder::operator=(JpegDecoder&&) noexcept = default;
JpegDecoder::~JpegDecoder() = default;

Result<JpegDecoder> JpegDecoder::create(const DecodeLimits& limits) {
  if (auto st = limits.validate(); !st) return st.error();
  auto h = std::make_unique<Handle>();
  h->tj = tjInitDecompress();
  if (h->tj == nullptr)
    return make_error(ErrorCode::kInternal, std::string("JPEG: tjInitDecompress failed: ") + tjGetErrorStr());
  return JpegDecoder(limits, std::move(h));
}

Result<JpegInfo> JpegDecoder::inspect(std::span<const std::uint8_t> jpeg) {
  if (jpeg.empty()) return make_error(ErrorCode::kTruncated, "JPEG: empty input");
  if (jpeg.size() > limits_.max_bytes || jpeg.size() > ULONG_MAX) {
    return make_error(ErrorCode::kTooLarge, "JPEG: " + std::to_string(jpeg.size()) + " bytes exceeds max_bytes " +
                                                std::to_string(limits_.max_bytes));
  }
  auto prog = is_progressive(jpeg);
  if (!prog) return prog.error();
  int w = 0, h = 0, subsamp = 0, colorspace = 0;
  if (tjDecompressHeader3(handle_->tj, jpeg.data(), static_cast<unsigned long>(jpeg.size()), &w, &h, &subsamp,
                          &colorspace) != 0) {
    return make_error(ErrorCode::kInvalidArgument, std::string("JPEG: corrupt header: ") + tjGetErrorStr2(handle_->tj));
  }
  if (w < 0 || h < 0) return make_error(ErrorCode::kInvalidArgument, "JPEG: corrupt header: negative size");
  if (auto st = limits_.check("JPEG", static_cast<std::uint64_t>(w), static_cast<std::uint64_t>(h)); !st) {
    return st.error();
  }
  if (*prog && !limits_.allow_progressive) {
    return make_error(ErrorCode::kUnsupported, "JPEG: progressive or arithmetic-coded frames are refused");
  }
  return JpegInfo{static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h), *prog};
}

Status JpegDecoder::decode(std::span<const std::uint8_t> jpeg, RgbImage& out) {
  auto info = inspect(jpeg);
  if (!info) return info.error();
  out.resize(info->width, info->height);  // keeps capacity across same-size frames
  const int rc =
      tjDecompress2(handle_->tj, jpeg.data(), static_cast<unsigned long>(jpeg.size()), out.pixels.data(),
                    static_cast<int>(info->width), 0, static_cast<int>(info->height), TJPF_RGB, TJFLAG_STOPONWARNING);
  if (rc != 0) {
    // A warning stopped the decode: libjpeg warns "Premature end of JPEG file" when the data runs
    // out, and "Corrupt JPEG data: ..." for bad entropy-coded data.
    const std::string msg = tjGetErrorStr2(handle_->tj);
    const bool truncated =
        tjGetErrorCode(handle_->tj) == TJERR_WARNING && msg.find("Premature end") != std::string::npos;
    return make_error(truncated ? ErrorCode::kTruncated : ErrorCode::kInvalidArgument,
                      std::string(truncated ? "JPEG: truncated data: " : "JPEG: corrupt data: ") + msg);
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// Encoder

struct JpegEncoder::Impl {
  tjhandle handle = nullptr;
  unsigned char* buffer = nullptr;  // tjAlloc'd, grown only when a larger frame arrives
  unsigned long capacity = 0;
  int quality = 80;
  ~Impl() {
    if (buffer) tjFree(buffer);
    if (handle) tjDestroy(handle);
  }
};

namespace {

bool quality_valid(int q) { return q >= 1 && q <= 100; }
Error quality_error(int q) {
  return make_error(ErrorCode::kInvalidArgument, "JPEG: quality must be in [1, 100], got " + std::to_string(q));
}

Status check_view(const ImageView& v) {
  if (v.width == 0 || v.height == 0 || v.planes[0] == nullptr) {
    return make_error(ErrorCode::kInvalidArgument, "JPEG: empty image");
  }
  if (v.width > INT_MAX || v.height > INT_MAX) {
    return make_error(ErrorCode::kInvalidArgument,
                      "JPEG: " + std::to_string(v.width) + "x" + std::to_string(v.height) + " is too large to encode");
  }
  if (v.layout == PixelLayout::kI420) {
    if (v.planes[1] == nullptr || v.planes[2] == nullptr) {
      return make_error(ErrorCode::kInvalidArgument, "JPEG: I420 image without chroma planes");
    }
  } else if (v.layout != PixelLayout::kRgb8 && v.layout != PixelLayout::kBgr8) {
    return make_error(ErrorCode::kUnsupported,
                      "JPEG: encodes rgb8, bgr8 or i420 pixels, got " + std::string(to_string(v.layout)));
  } else if (v.strides_bytes[0] != 0 && v.strides_bytes[0] < static_cast<std::uint64_t>(v.width) * 3) {
    return make_error(ErrorCode::kInvalidArgument,
                      "JPEG: row stride " + std::to_string(v.strides_bytes[0]) + " is below width * 3");
  }
  return {};
}

}  // namespace

Result<std::unique_ptr<JpegEncoder>> JpegEncoder::create(int quality) {
  if (!quality_valid(quality)) return quality_error(quality);
  auto impl = std::make_unique<Impl>();
  impl->handle = tjInitCompress();
  if (!impl->handle) {
    return make_error(ErrorCode::kInternal, std::string("JPEG: tjInitCompress failed: ") + tjGetErrorStr());
  }
  impl->quality = quality;
  return std::unique_ptr<JpegEncoder>(new JpegEncoder(std::move(impl)));
}

JpegEncoder::JpegEncoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
JpegEncoder::~JpegEncoder() = default;

Status JpegEncoder::set_quality(int quality) {
  if (!quality_valid(quality)) return quality_error(quality);
  impl_->quality = quality;
  return {};
}
int JpegEncoder::quality() const noexcept { return impl_->quality; }

Result<std::span<const std::uint8_t>> JpegEncoder::encode(const ImageView& view) {
  if (auto st = check_view(view); !st) return st.error();
  const int w = static_cast<int>(view.width);
  const int h = static_cast<int>(view.height);
  const unsigned long need = tjBufSize(w, h, TJSAMP_420);
  if (need == static_cast<unsigned long>(-1) || need > static_cast<unsigned long>(INT_MAX)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "JPEG: " + std::to_string(w) + "x" + std::to_string(h) + " is too large to encode");
  }
  if (need > impl_->capacity) {
    if (impl_->buffer) tjFree(impl_->buffer);
    impl_->buffer = tjAlloc(static_cast<int>(need));
    if (!impl_->buffer) {
      impl_->capacity = 0;
      return make_error(ErrorCode::kInternal, "JPEG: cannot allocate the output buffer");
    }
    impl_->capacity = need;
  }
  unsigned char* out = impl_->buffer;
  unsigned long size = impl_->capacity;
  int rc = 0;
  if (view.layout == PixelLayout::kI420) {
    std::array<const unsigned char*, 3> planes{view.planes[0], view.planes[1], view.planes[2]};
    std::array<int, 3> strides{static_cast<int>(view.strides_bytes[0]), static_cast<int>(view.strides_bytes[1]),
                               static_cast<int>(view.strides_bytes[2])};
    rc = tjCompressFromYUVPlanes(impl_->handle, planes.data(), w, strides.data(), h, TJSAMP_420, &out, &size,
                                 impl_->quality, TJFLAG_NOREALLOC);
  } else {
    const int pf = view.layout == PixelLayout::kBgr8 ? TJPF_BGR : TJPF_RGB;
    rc = tjCompress2(impl_->handle, view.planes[0], w, static_cast<int>(view.strides_bytes[0]), h, pf, &out, &size,
                     TJSAMP_420, impl_->quality, TJFLAG_NOREALLOC);
  }
  if (rc != 0) {
    return make_error(ErrorCode::kInternal, std::string("JPEG: encode failed: ") + tjGetErrorStr2(impl_->handle));
  }
  return std::span<const std::uint8_t>(out, size);
}

Result<std::vector<std::uint8_t>> encode_jpeg(const RgbImage& image, int quality) {
  if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "JPEG: encode_jpeg: invalid image");
  auto enc = JpegEncoder::create(quality);
  if (!enc) return enc.error();
  auto bytes = (*enc)->encode(ImageView::of(image));
  if (!bytes) return bytes.error();
  return std::vector<std::uint8_t>(bytes->begin(), bytes->end());
}

}  // namespace grasp::image
