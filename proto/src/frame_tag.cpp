#include "frame_tag.hpp"

#include <openssl/evp.h>

#include <algorithm>

#include "hmac.hpp"

namespace grasp::proto::detail {

namespace {

class HmacTag final : public FrameTag {
 public:
  explicit HmacTag(std::unique_ptr<HmacSha256> h) : h_(std::move(h)) {}
  bool tag(const FrameHeader&, std::span<const std::uint8_t> covered, std::span<std::uint8_t> out) override {
    return h_->tag(covered, out);
  }
  bool verify(const FrameHeader&, std::span<const std::uint8_t> covered,
              std::span<const std::uint8_t> expected) override {
    return h_->verify(covered, expected);
  }

 private:
  std::unique_ptr<HmacSha256> h_;
};

// RFC 8439 ChaCha20-Poly1305 with an empty plaintext and the frame as the additional data: the
// AEAD's tag is then a Poly1305 MAC under a one-time key drawn from ChaCha20(key, nonce). OpenSSL's
// AEAD does exactly that, with its NEON (Cortex-A72) and AVX paths, so nothing here is hand-rolled.
// Keyed once per context; each frame re-initialises only the nonce.
class ChaCha20Poly1305Tag final : public FrameTag {
 public:
  ~ChaCha20Poly1305Tag() override {
    EVP_CIPHER_CTX_free(enc_);
    EVP_CIPHER_CTX_free(dec_);
  }

  bool init(std::span<const std::uint8_t> key) {
    enc_ = EVP_CIPHER_CTX_new();
    dec_ = EVP_CIPHER_CTX_new();
    if (enc_ == nullptr || dec_ == nullptr || key.size() != kPoly1305KeySize) return false;
    return EVP_EncryptInit_ex(enc_, EVP_chacha20_poly1305(), nullptr, key.data(), nullptr) == 1 &&
           EVP_DecryptInit_ex(dec_, EVP_chacha20_poly1305(), nullptr, key.data(), nullptr) == 1;
  }

  bool tag(const FrameHeader& h, std::span<const std::uint8_t> covered, std::span<std::uint8_t> out) override {
    if (out.size() != kTagSize || !aad(enc_, h, covered, /*encrypt=*/true)) return false;
    int n = 0;
    std::uint8_t none[1];
    return EVP_EncryptFinal_ex(enc_, none, &n) == 1 &&
           EVP_CIPHER_CTX_ctrl(enc_, EVP_CTRL_AEAD_GET_TAG, static_cast<int>(kTagSize), out.data()) == 1;
  }

  bool verify(const FrameHeader& h, std::span<const std::uint8_t> covered,
              std::span<const std::uint8_t> expected) override {
    if (expected.size() != kTagSize || !aad(dec_, h, covered, /*encrypt=*/false)) return false;
    // OpenSSL keeps the expected tag in the context; ctrl takes a non-const pointer but only copies.
    std::uint8_t want[kTagSize];
    std::copy(expected.begin(), expected.end(), want);
    if (EVP_CIPHER_CTX_ctrl(dec_, EVP_CTRL_AEAD_SET_TAG, static_cast<int>(kTagSize), want) != 1) return false;
    int n = 0;
    std::uint8_t none[1];
    return EVP_DecryptFinal_ex(dec_, none, &n) == 1;  // compares in constant time
  }

 private:
  static bool aad(EVP_CIPHER_CTX* ctx, const FrameHeader& h, std::span<const std::uint8_t> covered, bool encrypt) {
    std::uint8_t nonce[12];
    poly1305_nonce(h, std::span<std::uint8_t, 12>(nonce));
    const int ok = encrypt ? EVP_EncryptInit_ex(ctx, nullptr, nullptr, nullptr, nonce)
                           : EVP_DecryptInit_ex(ctx, nullptr, nullptr, nullptr, nonce);
    if (ok != 1) return false;
    // EVP lengths are int: a frame is at most 1 GiB + 24 bytes (kMaxConfigurablePayload), so
    // one call always fits, but stay correct for any span.
    std::size_t off = 0;
    while (off < covered.size()) {
      const int chunk = static_cast<int>(std::min<std::size_t>(covered.size() - off, 1u << 30));
      int n = 0;
      const int r = encrypt ? EVP_EncryptUpdate(ctx, nullptr, &n, covered.data() + off, chunk)
                            : EVP_DecryptUpdate(ctx, nullptr, &n, covered.data() + off, chunk);
      if (r != 1) return false;
      off += static_cast<std::size_t>(chunk);
    }
    return true;
  }

  EVP_CIPHER_CTX* enc_ = nullptr;
  EVP_CIPHER_CTX* dec_ = nullptr;
};

}  // namespace

void poly1305_nonce(const FrameHeader& h, std::span<std::uint8_t, 12> out) noexcept {
  for (std::size_t i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(h.timestamp_us >> (8 * i));
  for (std::size_t i = 0; i < 4; ++i) out[8 + i] = static_cast<std::uint8_t>(h.sequence >> (8 * i));
}

std::unique_ptr<FrameTag> make_frame_tag(TagAlgorithm algorithm, std::span<const std::uint8_t> key) {
  switch (algorithm) {
    case TagAlgorithm::kHmacSha256: {
      auto h = HmacSha256::create(key);
      if (!h) return nullptr;
      return std::make_unique<HmacTag>(std::move(h));
    }
    case TagAlgorithm::kChaCha20Poly1305: {
      auto t = std::make_unique<ChaCha20Poly1305Tag>();
      if (!t->init(key)) return nullptr;
      return t;
    }
  }
  return nullptr;
}

}  // namespace grasp::proto::detail
