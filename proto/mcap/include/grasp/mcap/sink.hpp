#pragma once
// Where MCAP bytes go (Writer) and where they come from (StreamReader). The file versions are in
// file.hpp; MemorySink / MemorySource are for tests and in-memory use.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "grasp/proto/result.hpp"

namespace grasp::mcap {

class Sink {
 public:
  virtual ~Sink() = default;
  // All of `bytes` or an error (a short write is an error).
  virtual Status write(std::span<const std::uint8_t> bytes) = 0;
  virtual Status flush() { return {}; }
};

class MemorySink : public Sink {
 public:
  Status write(std::span<const std::uint8_t> bytes) override {
    bytes_.insert(bytes_.end(), bytes.begin(), bytes.end());
    return {};
  }
  [[nodiscard]] const std::vector<std::uint8_t>& bytes() const noexcept { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

class Source {
 public:
  virtual ~Source() = default;
  // Up to dst.size() bytes; fewer only at the end of the input (0: the end). Errors are I/O errors.
  virtual Result<std::size_t> read(std::span<std::uint8_t> dst) = 0;
};

// Reads a byte span it does not own.
class MemorySource : public Source {
 public:
  explicit MemorySource(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  Result<std::size_t> read(std::span<std::uint8_t> dst) override;

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
};

}  // namespace grasp::mcap
