// JPEG/PNG file decoding and PNG writing for the replay camera, tests and charts.
#include <png.h>
#include <turbojpeg.h>

#include <cstdio>
#include <fstream>
#include <iterator>

#include "grasp/hal/replay_camera.hpp"

namespace grasp::hal {

namespace {

bool has_suffix(const std::filesystem::path& p, std::initializer_list<const char*> exts) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* x : exts) {
    if (e == x) return true;
  }
  return false;
}

Result<RgbImage> decode_jpeg(const std::filesystem::path& file, std::uint32_t max_pixels) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(ErrorCode::kNotFound, "camera: cannot open " + file.string());
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  tjhandle h = tjInitDecompress();
  if (!h) return make_error(ErrorCode::kInternal, "camera: tjInitDecompress failed");
  int w = 0, hh = 0, subsamp = 0, colorspace = 0;
  RgbImage img;
  Status st;
  if (tjDecompressHeader3(h, bytes.data(), bytes.size(), &w, &hh, &subsamp, &colorspace) != 0) {
    st = make_error(ErrorCode::kInvalidArgument,
                    "camera: " + file.string() + " is not a readable JPEG: " + tjGetErrorStr2(h));
  } else if (w <= 0 || hh <= 0 || static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(hh) > max_pixels) {
    st = make_error(ErrorCode::kTooLarge, "camera: " + file.string() + " is " + std::to_string(w) + "x" +
                                              std::to_string(hh) + ", above the limit of " +
                                              std::to_string(max_pixels) + " pixels");
  } else {
    img.width = static_cast<std::uint32_t>(w);
    img.height = static_cast<std::uint32_t>(hh);
    img.rgb.resize(static_cast<std::size_t>(w) * hh * 3);
    if (tjDecompress2(h, bytes.data(), bytes.size(), img.rgb.data(), w, w * 3, hh, TJPF_RGB, 0) != 0) {
      st = make_error(ErrorCode::kInvalidArgument,
                      "camera: decoding " + file.string() + " failed: " + tjGetErrorStr2(h));
    }
  }
  tjDestroy(h);
  if (!st) return st.error();
  return img;
}

Result<RgbImage> decode_png(const std::filesystem::path& file, std::uint32_t max_pixels) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.c_str())) {
    return make_error(ErrorCode::kInvalidArgument,
                      "camera: " + file.string() + " is not a readable PNG: " + image.message);
  }
  if (static_cast<std::uint64_t>(image.width) * image.height > max_pixels || image.width == 0) {
    png_image_free(&image);
    return make_error(ErrorCode::kTooLarge, "camera: " + file.string() + " is " + std::to_string(image.width) + "x" +
                                                std::to_string(image.height) + ", above the limit of " +
                                                std::to_string(max_pixels) + " pixels");
  }
  image.format = PNG_FORMAT_RGB;
  RgbImage img;
  img.width = image.width;
  img.height = image.height;
  img.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, img.rgb.data(), 0, nullptr)) {
    return make_error(ErrorCode::kInvalidArgument, "camera: decoding " + file.string() + " failed: " + image.message);
  }
  return img;
}

}  // namespace

Result<RgbImage> decode_image_file(const std::filesystem::path& file, std::uint32_t max_pixels) {
  if (has_suffix(file, {".jpg", ".jpeg"})) return decode_jpeg(file, max_pixels);
  if (has_suffix(file, {".png"})) return decode_png(file, max_pixels);
  return make_error(ErrorCode::kUnsupported, "camera: " + file.string() + " is neither .jpg/.jpeg nor .png");
}

Status write_png_rgb(const std::filesystem::path& file, std::uint32_t width, std::uint32_t height,
                     const std::uint8_t* rgb) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = width;
  image.height = height;
  image.format = PNG_FORMAT_RGB;
  if (!png_image_write_to_file(&image, file.c_str(), 0, rgb, 0, nullptr)) {
    return make_error(ErrorCode::kIo, "png: writing " + file.string() + " failed: " + image.message);
  }
  return {};
}

}  // namespace grasp::hal
