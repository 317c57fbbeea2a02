#include "hmac.hpp"

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/params.h>

#include <array>
#include <cstring>

namespace grasp::proto::detail {

struct HmacSha256::State {
  EVP_MAC* mac = nullptr;
  EVP_MAC_CTX* ctx = nullptr;
  ~State() {
    EVP_MAC_CTX_free(ctx);
    EVP_MAC_free(mac);
  }
};

std::unique_ptr<HmacSha256> HmacSha256::create(std::span<const std::uint8_t> key) {
  std::unique_ptr<HmacSha256> h(new HmacSha256());
  h->s_ = std::make_unique<State>();
  h->s_->mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (h->s_->mac == nullptr) return nullptr;
  h->s_->ctx = EVP_MAC_CTX_new(h->s_->mac);
  if (h->s_->ctx == nullptr) return nullptr;
  char digest[] = "SHA256";
  OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                         OSSL_PARAM_construct_end()};
  if (EVP_MAC_init(h->s_->ctx, key.data(), key.size(), params) != 1) return nullptr;
  return h;
}

HmacSha256::~HmacSha256() = default;

bool HmacSha256::tag(std::span<const std::uint8_t> data, std::span<std::uint8_t> out) {
  std::array<std::uint8_t, 32> full{};
  std::size_t len = 0;
  if (out.size() > full.size()) return false;
  if (EVP_MAC_init(s_->ctx, nullptr, 0, nullptr) != 1) return false;
  if (EVP_MAC_update(s_->ctx, data.data(), data.size()) != 1) return false;
  if (EVP_MAC_final(s_->ctx, full.data(), &len, full.size()) != 1 || len != full.size()) return false;
  std::memcpy(out.data(), full.data(), out.size());
  return true;
}

bool HmacSha256::verify(std::span<const std::uint8_t> data, std::span<const std::uint8_t> expected) {
  std::array<std::uint8_t, 32> mine{};
  if (expected.size() > mine.size() || expected.empty()) return false;
  if (!tag(data, std::span<std::uint8_t>(mine.data(), expected.size()))) return false;
  return CRYPTO_memcmp(mine.data(), expected.data(), expected.size()) == 0;
}

}  // namespace grasp::proto::detail
