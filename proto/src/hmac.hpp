#pragma once
// Internal: HMAC-SHA256 through OpenSSL 3 EVP_MAC, keyed once and re-initialised per tag
// (EVP_MAC_init with a null key reuses the key), so tagging a frame allocates nothing.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

namespace grasp::proto::detail {

class HmacSha256 {
 public:
  static std::unique_ptr<HmacSha256> create(std::span<const std::uint8_t> key);
  ~HmacSha256();
  HmacSha256(const HmacSha256&) = delete;
  HmacSha256& operator=(const HmacSha256&) = delete;

  // Truncated tag: the first out.size() (<= 32) bytes of HMAC-SHA256(key, data).
  bool tag(std::span<const std::uint8_t> data, std::span<std::uint8_t> out);

  // Constant-time comparison (CRYPTO_memcmp) of the computed tag with `expected`.
  bool verify(std::span<const std::uint8_t> data, std::span<const std::uint8_t> expected);

 private:
  HmacSha256() = default;
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace grasp::proto::detail
