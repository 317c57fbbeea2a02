#include "grasp/image/file.hpp"

#include <fstream>

#include "grasp/image/decode.hpp"
#include "grasp/image/png.hpp"

namespace grasp::image {

Result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& file, std::size_t max_bytes) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return make_error(ErrorCode::kNotFound, file.string() + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0) return make_error(ErrorCode::kIo, file.string() + ": cannot tell its size");
  // Bounded before reading: nothing is allocated for a file the caller would refuse anyway.
  if (static_cast<std::uint64_t>(size) > max_bytes) {
    return make_error(ErrorCode::kTooLarge, file.string() + ": " + std::to_string(size) + " bytes exceeds max_bytes " +
                                                std::to_string(max_bytes));
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.seekg(0, std::ios::beg);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (in.gcount() != size) return make_error(ErrorCode::kIo, file.string() + ": read failed");
  return bytes;
}

Status write_file(const std::filesystem::path& file, std::span<const std::uint8_t> bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) return make_error(ErrorCode::kIo, file.string() + ": cannot open for writing");
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out) return make_error(ErrorCode::kIo, file.string() + ": write failed");
  return {};
}

Status read_image_file(const std::filesystem::path& file, const DecodeLimits& limits, RgbImage& out) {
  auto bytes = read_file(file, limits.max_bytes);
  if (!bytes) return bytes.error();
  if (auto st = decode_image(*bytes, limits, out); !st) {
    return make_error(st.error().code, file.string() + ": " + st.error().message);
  }
  return {};
}

Result<RgbImage> read_image_file(const std::filesystem::path& file, const DecodeLimits& limits) {
  RgbImage img;
  if (auto st = read_image_file(file, limits, img); !st) return st.error();
  return img;
}

Status write_png_file(const std::filesystem::path& file, const ImageView& view) {
  auto png = encode_png(view);
  if (!png) return make_error(png.error().code, file.string() + ": " + png.error().message);
  return write_file(file, *png);
}

}  // namespace grasp::image
