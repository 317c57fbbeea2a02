#include "grasp/session/handshake.hpp"

#include <algorithm>
#include <initializer_list>
#include <string>

#include <openssl/evp.h>
#include <openssl/hmac.h>

namespace grasp::session {

namespace {

// HMAC-SHA256(key, label 0x00 part 0x00 part ...): the 0x00 separators keep ("ab","c") and
// ("a","bc") apart.
Result<std::vector<std::uint8_t>> labelled_hmac(std::span<const std::uint8_t> key, std::string_view what,
                                                std::initializer_list<std::string_view> parts) {
  std::string msg;
  bool first = true;
  for (const auto part : parts) {
    if (!first) msg.push_back('\0');
    msg.append(part);
    first = false;
  }
  std::vector<std::uint8_t> out(EVP_MAX_MD_SIZE);
  unsigned int len = 0;
  if (HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), reinterpret_cast<const unsigned char*>(msg.data()),
           msg.size(), out.data(), &len) == nullptr ||
      len != kSessionKeySize) {
    return make_error(ErrorCode::kInternal, std::string(what) + ": HMAC-SHA256 failed");
  }
  out.resize(len);
  return out;
}

static_assert(kSessionKeySize == proto::kPoly1305KeySize, "a direction key is one HMAC-SHA256 output");

}  // namespace

Result<std::vector<std::uint8_t>> derive_session_key(std::span<const std::uint8_t> psk,
                                                     std::string_view initiator_nonce,
                                                     std::string_view responder_nonce) {
  if (initiator_nonce.empty() || responder_nonce.empty()) {
    return make_error(ErrorCode::kInvalidArgument, "session key: both nonces must be non-empty");
  }
  if (psk.empty()) return std::vector<std::uint8_t>{};
  return labelled_hmac(psk, "session key", {"grasp-link-session-v1", initiator_nonce, responder_nonce});
}

Result<SessionCodecKeys> session_codec_keys(std::span<const std::uint8_t> psk, std::string_view initiator_nonce,
                                            std::string_view responder_nonce, bool poly1305, HandshakeRole self) {
  auto k = derive_session_key(psk, initiator_nonce, responder_nonce);
  if (!k) return k.error();
  SessionCodecKeys out;
  if (k->empty() || !poly1305) {
    out.send = *k;
    out.receive = std::move(*k);
    return out;
  }
  const HandshakeRole peer = self == HandshakeRole::kInitiator ? HandshakeRole::kResponder : HandshakeRole::kInitiator;
  const auto name = [](HandshakeRole r) { return r == HandshakeRole::kInitiator ? "initiator" : "responder"; };
  auto send = labelled_hmac(*k, "direction key", {"grasp-link-direction-v1", name(self)});
  auto receive = labelled_hmac(*k, "direction key", {"grasp-link-direction-v1", name(peer)});
  if (!send) return send.error();
  if (!receive) return receive.error();
  out.tag = proto::TagAlgorithm::kChaCha20Poly1305;
  out.send = std::move(*send);
  out.receive = std::move(*receive);
  return out;
}

Status validate_psk(std::span<const std::uint8_t> psk, bool allow_unsigned) {
  if (psk.empty() && !allow_unsigned) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.psk_hex: a pre-shared key is required (or set link.allow_unsigned for development)");
  }
  if (!psk.empty() && psk.size() < proto::kMinPskSize) {
    return make_error(ErrorCode::kInvalidArgument, "link.psk_hex: must be >= " + std::to_string(proto::kMinPskSize) +
                                                       " bytes, got " + std::to_string(psk.size()));
  }
  return {};
}

Status check_hello(const proto::Hello& hello) {
  if (hello.protocol_version != proto::kProtocolVersion) {
    return make_error(ErrorCode::kBadVersion, "hello.protocol_version: expected " +
                                                  std::to_string(proto::kProtocolVersion) + ", got " +
                                                  std::to_string(hello.protocol_version));
  }
  if (hello.nonce.empty()) return make_error(ErrorCode::kInvalidArgument, "hello.nonce: must not be empty");
  if (hello.robot_name.empty()) return make_error(ErrorCode::kInvalidArgument, "hello.robot_name: must not be empty");
  return {};
}

Status check_hello_ack(const proto::HelloAck& ack, std::string_view our_nonce) {
  if (ack.protocol_version != proto::kProtocolVersion) {
    return make_error(ErrorCode::kBadVersion, "hello_ack.protocol_version: expected " +
                                                  std::to_string(proto::kProtocolVersion) + ", got " +
                                                  std::to_string(ack.protocol_version));
  }
  if (ack.role != proto::Role::kHost) {
    return make_error(ErrorCode::kInvalidArgument, "hello_ack.role: expected \"host\"");
  }
  if (ack.peer_nonce != our_nonce) {
    return make_error(ErrorCode::kReplay, "hello_ack.peer_nonce: does not echo our nonce (stale or replayed answer)");
  }
  if (ack.nonce.empty()) return make_error(ErrorCode::kInvalidArgument, "hello_ack.nonce: must not be empty");
  return {};
}

bool has_capability(const std::vector<std::string>& caps, std::string_view cap) noexcept {
  return std::any_of(caps.begin(), caps.end(), [&](const std::string& c) { return c == cap; });
}

bool session_uses_poly1305(const std::vector<std::string>& hello_caps,
                           const std::vector<std::string>& ack_caps) noexcept {
  return has_capability(hello_caps, kCapabilityTagPoly1305) && has_capability(ack_caps, kCapabilityTagPoly1305);
}

}  // namespace grasp::session
