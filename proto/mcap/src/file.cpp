// FileSink / FileSource: stdio, errors naming the path and errno's text.
#include "grasp/mcap/file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace grasp::mcap {

namespace {
Error os_error(const std::string& what) {
  const int e = errno;
  return make_error(e == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo, what + ": " + std::strerror(e));
}
}  // namespace

Result<std::unique_ptr<FileSink>> FileSink::create(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return os_error("mcap: cannot create " + path);
  return std::unique_ptr<FileSink>(new FileSink(f, path));
}

FileSink::~FileSink() {
  if (f_ != nullptr) std::fclose(f_);
}

Status FileSink::write(std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return {};
  if (std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size()) {
    return os_error(path_ + ": write failed at byte " + std::to_string(written_));
  }
  written_ += bytes.size();
  return {};
}

Status FileSink::flush() {
  if (std::fflush(f_) != 0) return os_error(path_ + ": flush failed");
  if (::fsync(::fileno(f_)) != 0 && errno != EINVAL) return os_error(path_ + ": fsync failed");
  return {};
}

Result<std::unique_ptr<FileSource>> FileSource::open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return os_error("mcap: cannot open " + path);
  return std::unique_ptr<FileSource>(new FileSource(f, path));
}

FileSource::~FileSource() {
  if (f_ != nullptr) std::fclose(f_);
}

Result<std::size_t> FileSource::read(std::span<std::uint8_t> dst) {
  const std::size_t n = std::fread(dst.data(), 1, dst.size(), f_);
  if (n < dst.size() && std::ferror(f_) != 0) return os_error("mcap: " + path_ + ": read failed");
  return n;
}

}  // namespace grasp::mcap
