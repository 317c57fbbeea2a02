#include "grasp/render/image_codec.hpp"

#include <cstring>
#include <memory>

#include <png.h>
#include <turbojpeg.h>

namespace grasp::render::codec {
namespace {

constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool is_png(std::span<const std::uint8_t> b) {
  return b.size() >= sizeof kPngSignature && std::memcmp(b.data(), kPngSignature, sizeof kPngSignature) == 0;
}
bool is_jpeg(std::span<const std::uint8_t> b) { return b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF; }

Status check_size(std::int64_t w, std::int64_t h, const std::string& what) {
  if (w <= 0 || h <= 0) return make_error(ErrorCode::kInvalidArgument, what + ": image has no pixels");
  if (w > kMaxDecodeSide || h > kMaxDecodeSide || w * h > kMaxDecodePixels) {
    return make_error(ErrorCode::kTooLarge, what + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
                                                ", above the " + std::to_string(kMaxDecodeSide) + " px side / " +
                                                std::to_string(kMaxDecodePixels) + " px limit");
  }
  return {};
}

// png_image owns libpng state between begin_read and finish_read; free it on every path.
struct PngImageGuard {
  png_image* image;
  ~PngImageGuard() { png_image_free(image); }
};

Result<cv::Mat> decode_png(std::span<const std::uint8_t> bytes, const std::string& what) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  PngImageGuard guard{&image};
  if (png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()) == 0) {
    return make_error(ErrorCode::kInvalidArgument, what + ": corrupt PNG (" + image.message + ")");
  }
  if (auto st = check_size(image.width, image.height, what); !st.ok()) return st.error();
  image.format = PNG_FORMAT_BGR;
  cv::Mat out(static_cast<int>(image.height), static_cast<int>(image.width), CV_8UC3);
  const png_color black{0, 0, 0};  // alpha is composed over black, as a viewer with no page would show it
  if (png_image_finish_read(&image, &black, out.data, static_cast<png_int_32>(out.step), nullptr) == 0) {
    return make_error(ErrorCode::kInvalidArgument, what + ": corrupt PNG (" + image.message + ")");
  }
  return out;
}

struct TjDeleter {
  void operator()(void* h) const { tjDestroy(h); }
};

Result<cv::Mat> decode_jpeg(std::span<const std::uint8_t> bytes, const std::string& what) {
  std::unique_ptr<void, TjDeleter> tj(tjInitDecompress());
  if (!tj) return make_error(ErrorCode::kInternal, what + ": cannot create a JPEG decompressor");
  int w = 0, h = 0, subsamp = 0, colourspace = 0;
  // Header first: the size is bounded before the pixels are allocated.
  if (tjDecompressHeader3(tj.get(), bytes.data(), static_cast<unsigned long>(bytes.size()), &w, &h, &subsamp,
                          &colourspace) != 0) {
    return make_error(ErrorCode::kInvalidArgument, what + ": corrupt JPEG header (" + tjGetErrorStr2(tj.get()) + ")");
  }
  if (auto st = check_size(w, h, what); !st.ok()) return st.error();
  cv::Mat out(h, w, CV_8UC3);
  if (tjDecompress2(tj.get(), bytes.data(), static_cast<unsigned long>(bytes.size()), out.data, w,
                    static_cast<int>(out.step), h, TJPF_BGR, TJFLAG_NOREALLOC) != 0 &&
      tjGetErrorCode(tj.get()) == TJERR_FATAL) {
    return make_error(ErrorCode::kInvalidArgument, what + ": corrupt JPEG (" + tjGetErrorStr2(tj.get()) + ")");
  }
  return out;
}

}  // namespace

Result<std::vector<std::uint8_t>> encode_png(const cv::Mat& image) {
  if (image.empty()) return make_error(ErrorCode::kInvalidArgument, "encode_png: empty image");
  png_uint_32 format = 0;
  switch (image.type()) {
    case CV_8UC1:
      format = PNG_FORMAT_GRAY;
      break;
    case CV_8UC3:
      format = PNG_FORMAT_BGR;
      break;
    case CV_8UC4:
      format = PNG_FORMAT_BGRA;
      break;
    default:
      return make_error(
          ErrorCode::kInvalidArgument,
          "encode_png: pixel type must be 8-bit grey, BGR or BGRA, got OpenCV type " + std::to_string(image.type()));
  }
  png_image desc{};
  desc.version = PNG_IMAGE_VERSION;
  desc.width = static_cast<png_uint_32>(image.cols);
  desc.height = static_cast<png_uint_32>(image.rows);
  desc.format = format;
  const auto stride = static_cast<png_int_32>(image.step);
  // Two passes: the first sizes the buffer, the second writes it.
  png_alloc_size_t size = 0;
  if (png_image_write_to_memory(&desc, nullptr, &size, 0, image.data, stride, nullptr) == 0) {
    std::string msg = desc.message;
    png_image_free(&desc);
    return make_error(ErrorCode::kInternal, "encode_png: libpng: " + msg);
  }
  std::vector<std::uint8_t> out(size);
  if (png_image_write_to_memory(&desc, out.data(), &size, 0, image.data, stride, nullptr) == 0) {
    std::string msg = desc.message;
    png_image_free(&desc);
    return make_error(ErrorCode::kInternal, "encode_png: libpng: " + msg);
  }
  out.resize(size);
  return out;
}

Result<cv::Mat> decode_bgr(std::span<const std::uint8_t> bytes, const std::string& what) {
  if (is_png(bytes)) return decode_png(bytes, what);
  if (is_jpeg(bytes)) return decode_jpeg(bytes, what);
  return make_error(ErrorCode::kUnsupported, what + ": not a PNG or JPEG file (this build reads only those two)");
}

}  // namespace grasp::render::codec
