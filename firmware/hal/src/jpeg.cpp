#include "grasp/hal/jpeg.hpp"

#include <turbojpeg.h>

#include <array>

namespace grasp::hal {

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
  return make_error(ErrorCode::kInvalidArgument, "jpeg: quality must be in [1, 100], got " + std::to_string(q));
}
}  // namespace

Result<std::unique_ptr<JpegEncoder>> JpegEncoder::create(int quality) {
  if (!quality_valid(quality)) return quality_error(quality);
  auto impl = std::make_unique<Impl>();
  impl->handle = tjInitCompress();
  if (!impl->handle)
    return make_error(ErrorCode::kInternal, std::string("jpeg: tjInitCompress failed: ") + tjGetErrorStr());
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

Result<std::span<const std::uint8_t>> JpegEncoder::encode(const FrameView& frame) {
  if (frame.width == 0 || frame.height == 0 || frame.planes[0] == nullptr) {
    return make_error(ErrorCode::kInvalidArgument, "jpeg: empty frame");
  }
  const int w = static_cast<int>(frame.width);
  const int h = static_cast<int>(frame.height);
  const unsigned long need = tjBufSize(w, h, TJSAMP_420);
  if (need > impl_->capacity) {
    if (impl_->buffer) tjFree(impl_->buffer);
    impl_->buffer = tjAlloc(static_cast<int>(need));
    if (!impl_->buffer) {
      impl_->capacity = 0;
      return make_error(ErrorCode::kInternal, "jpeg: cannot allocate output buffer");
    }
    impl_->capacity = need;
  }
  unsigned char* out = impl_->buffer;
  unsigned long size = impl_->capacity;
  int rc = 0;
  if (frame.format == PixelFormat::kYuv420) {
    if (!frame.planes[1] || !frame.planes[2])
      return make_error(ErrorCode::kInvalidArgument, "jpeg: YUV420 frame without chroma planes");
    std::array<const unsigned char*, 3> planes{frame.planes[0], frame.planes[1], frame.planes[2]};
    std::array<int, 3> strides{static_cast<int>(frame.strides_bytes[0]), static_cast<int>(frame.strides_bytes[1]),
                               static_cast<int>(frame.strides_bytes[2])};
    rc = tjCompressFromYUVPlanes(impl_->handle, planes.data(), w, strides.data(), h, TJSAMP_420, &out, &size,
                                 impl_->quality, TJFLAG_NOREALLOC);
  } else {
    const int pf = frame.format == PixelFormat::kBgr24 ? TJPF_BGR : TJPF_RGB;
    rc = tjCompress2(impl_->handle, frame.planes[0], w, static_cast<int>(frame.strides_bytes[0]), h, pf, &out, &size,
                     TJSAMP_420, impl_->quality, TJFLAG_NOREALLOC);
  }
  if (rc != 0)
    return make_error(ErrorCode::kInternal, std::string("jpeg: encode failed: ") + tjGetErrorStr2(impl_->handle));
  return std::span<const std::uint8_t>(out, size);
}

}  // namespace grasp::hal
