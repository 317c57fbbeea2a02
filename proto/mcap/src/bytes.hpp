#pragma once
// Little-endian MCAP primitives (private to grasp_mcap): appending to a byte vector, and a
// bounds-checked cursor over a record body. Strings and byte arrays carry a u32 length prefix,
// maps and arrays a u32 byte-length prefix.
#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/mcap/records.hpp"

namespace grasp::mcap::detail {

using Bytes = std::vector<std::uint8_t>;

template <typename T>
void put_le(Bytes& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_u8(Bytes& out, std::uint8_t v) { out.push_back(v); }
inline void put_u16(Bytes& out, std::uint16_t v) { put_le(out, v); }
inline void put_u32(Bytes& out, std::uint32_t v) { put_le(out, v); }
inline void put_u64(Bytes& out, std::uint64_t v) { put_le(out, v); }
inline void put_raw(Bytes& out, std::span<const std::uint8_t> b) { out.insert(out.end(), b.begin(), b.end()); }
inline void put_string(Bytes& out, std::string_view s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}
inline void put_bytes32(Bytes& out, std::span<const std::uint8_t> b) {
  put_u32(out, static_cast<std::uint32_t>(b.size()));
  put_raw(out, b);
}
// Overwrites a u32/u64 written earlier at `at` (for length prefixes known only afterwards).
template <typename T>
void patch_le(Bytes& out, std::size_t at, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Opens a record: opcode + a length patched by end_record().
inline std::size_t begin_record(Bytes& out, Opcode op) {
  put_u8(out, static_cast<std::uint8_t>(op));
  const std::size_t at = out.size();
  put_u64(out, 0);
  return at;
}
inline void end_record(Bytes& out, std::size_t at) {
  patch_le<std::uint64_t>(out, at, out.size() - at - sizeof(std::uint64_t));
}

// Reads a record body; any read past the end sets ok = false and yields zeros.
class Cursor {
 public:
  explicit Cursor(std::span<const std::uint8_t> b) : b_(b) {}
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  [[nodiscard]] std::size_t pos() const noexcept { return pos_; }
  [[nodiscard]] std::size_t left() const noexcept { return ok_ ? b_.size() - pos_ : 0; }

  template <typename T>
  T le() {
    if (!take(sizeof(T))) return T{};
    T v{};
    for (std::size_t i = 0; i < sizeof(T); ++i)
      v = static_cast<T>(v | (static_cast<T>(b_[pos_ - sizeof(T) + i]) << (8 * i)));
    return v;
  }
  std::uint8_t u8() { return le<std::uint8_t>(); }
  std::uint16_t u16() { return le<std::uint16_t>(); }
  std::uint32_t u32() { return le<std::uint32_t>(); }
  std::uint64_t u64() { return le<std::uint64_t>(); }
  std::span<const std::uint8_t> raw(std::uint64_t n) {
    if (n > left() || !take(static_cast<std::size_t>(n))) return {};
    return b_.subspan(pos_ - static_cast<std::size_t>(n), static_cast<std::size_t>(n));
  }
  std::string string() {
    auto r = raw(u32());
    return {r.begin(), r.end()};
  }
  std::vector<std::uint8_t> bytes32() {
    auto r = raw(u32());
    return {r.begin(), r.end()};
  }
  std::span<const std::uint8_t> rest() { return raw(left()); }

 private:
  bool take(std::size_t n) {
    if (!ok_ || b_.size() - pos_ < n) {
      ok_ = false;
      return false;
    }
    pos_ += n;
    return true;
  }
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace grasp::mcap::detail
