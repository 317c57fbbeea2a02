#pragma once
// The link handshake, shared by the firmware client and the host server (pure logic, no I/O).
//
//   initiator (robot or operator)            responder (grasp-host serve)
//   Hello{role, name, caps, nonce_i}  --->   signed with the PSK
//                                     <---   HelloAck{nonce_r, peer_nonce = nonce_i}, signed with the PSK
//   both derive K = session_key(psk, nonce_i, nonce_r), then the codec keys (session_codec_keys):
//     both listed "tag.chacha20-poly1305": one key per direction from K, ChaCha20-Poly1305 tags
//     (PROTOCOL.md F16); otherwise K both ways with HMAC-SHA256 tags (F10)
//   Heartbeat (signed)                --->   key confirmation: the session is up
//   ... every later frame, both ways, is signed with the codec keys ...
//
// Why a per-connection key: the proto Decoder's replay window rejects a frame that is not newer
// than the last one seen, but only within one Decoder. A recorded session replayed into a new
// connection meets fresh nonces, hence a different K, and every frame after the Hello fails
// authentication. A replayed HelloAck fails the peer_nonce check. Neither side sends anything
// between its handshake message and the peer's answer, so no byte is ever buffered under the old
// key when a Decoder is rebuilt with K.
//
// Why Poly1305 when both offer it: the Pi 4's Cortex-A72 has no SHA-2 instructions, so HMAC-SHA256
// over every JPEG is the firmware's largest per-frame crypto cost; the negotiation keeps peers
// that predate it working with HMAC. Why one key per direction: F16's nonce is the sender's
// (timestamp, sequence), and the two directions' streams could produce the same pair.
//
// With an empty PSK the link is unsigned (development only; the daemons refuse it unless told).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::session {

inline constexpr std::size_t kSessionKeySize = 32;  // bytes, HMAC-SHA256 output
// A Hello's payload is small (name, <= 32 capabilities, nonce): a responder buffers no more than
// this from a peer it has not authenticated.
inline constexpr std::uint32_t kMaxHelloPayload = 8192;
// A Hello with role "host" and this capability opens an operator (control) connection; its
// robot_name names the robot the operator's Tasks are for.
inline constexpr std::string_view kCapabilityOperator = "operator";
inline constexpr std::string_view kCapabilityFrames = "frames.jpeg";
inline constexpr std::string_view kCapabilityTasks = "tasks";
// In a Hello: "I can tag with ChaCha20-Poly1305". In the HelloAck: "this session does".
inline constexpr std::string_view kCapabilityTagPoly1305 = "tag.chacha20-poly1305";

enum class HandshakeRole : std::uint8_t { kInitiator, kResponder };

// What one side's Encoder (send) and Decoder (receive) use once the handshake is done.
struct SessionCodecKeys {
  proto::TagAlgorithm tag = proto::TagAlgorithm::kHmacSha256;
  std::vector<std::uint8_t> send;
  std::vector<std::uint8_t> receive;
};

// K = HMAC-SHA256(psk, "grasp-link-session-v1" 0x00 initiator_nonce 0x00 responder_nonce).
// Empty psk -> empty key (unsigned link). Fails if a nonce is empty.
Result<std::vector<std::uint8_t>> derive_session_key(std::span<const std::uint8_t> psk,
                                                     std::string_view initiator_nonce,
                                                     std::string_view responder_nonce);

// The codec keys of `self`. HMAC: send = receive = K. Poly1305: the key of the frames a side
// sends is HMAC-SHA256(K, "grasp-link-direction-v1" 0x00 "initiator" | "responder"), so the two
// sides' send and receive keys pair up. Empty psk -> empty keys (unsigned link).
Result<SessionCodecKeys> session_codec_keys(std::span<const std::uint8_t> psk, std::string_view initiator_nonce,
                                            std::string_view responder_nonce, bool poly1305, HandshakeRole self);

// Both daemons' rule for the configured key: >= proto::kMinPskSize bytes, or empty only with
// allow_unsigned. Errors name the key ("link.psk_hex: ...").
Status validate_psk(std::span<const std::uint8_t> psk, bool allow_unsigned);

// Checks a received Hello: protocol version, and for the server the expected role.
Status check_hello(const proto::Hello& hello);
// Checks a received HelloAck against the Hello we sent (version, role kHost, nonce echo).
Status check_hello_ack(const proto::HelloAck& ack, std::string_view our_nonce);

[[nodiscard]] bool has_capability(const std::vector<std::string>& caps, std::string_view cap) noexcept;

// The session tags with ChaCha20-Poly1305 when the Hello offered it and the HelloAck took it
// (the responder lists it in its HelloAck exactly when the Hello did).
[[nodiscard]] bool session_uses_poly1305(const std::vector<std::string>& hello_caps,
                                         const std::vector<std::string>& ack_caps) noexcept;

}  // namespace grasp::session
