#pragma once
// The link handshake, shared by the firmware client and the host server (pure logic, no I/O).
//
//   initiator (robot or operator)            responder (grasp-host serve)
//   Hello{role, name, caps, nonce_i}  --->   signed with the PSK
//                                     <---   HelloAck{nonce_r, peer_nonce = nonce_i}, signed with the PSK
//   both derive K = session_key(psk, nonce_i, nonce_r)
//   Heartbeat (signed with K)         --->   key confirmation: the session is up
//   ... every later frame, both ways, is signed with K ...
//
// Why a per-connection key: the proto Decoder's replay window rejects a frame that is not newer
// than the last one seen, but only within one Decoder. A recorded session replayed into a new
// connection meets fresh nonces, hence a different K, and every frame after the Hello fails
// authentication. A replayed HelloAck fails the peer_nonce check. Neither side sends anything
// between its handshake message and the peer's answer, so no byte is ever buffered under the old
// key when a Decoder is rebuilt with K.
//
// With an empty PSK the link is unsigned (development only; the daemons refuse it unless told).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::link {

inline constexpr std::size_t kSessionKeySize = 32;  // bytes, HMAC-SHA256 output
// A Hello with role "host" and this capability opens an operator (control) connection; its
// robot_name names the robot the operator's Tasks are for.
inline constexpr std::string_view kCapabilityOperator = "operator";
inline constexpr std::string_view kCapabilityFrames = "frames.jpeg";
inline constexpr std::string_view kCapabilityTasks = "tasks";

// K = HMAC-SHA256(psk, "grasp-link-session-v1" 0x00 initiator_nonce 0x00 responder_nonce).
// Empty psk -> empty key (unsigned link). Fails if a nonce is empty.
Result<std::vector<std::uint8_t>> derive_session_key(std::span<const std::uint8_t> psk,
                                                     std::string_view initiator_nonce,
                                                     std::string_view responder_nonce);

// Checks a received Hello: protocol version, and for the server the expected role.
Status check_hello(const proto::Hello& hello);
// Checks a received HelloAck against the Hello we sent (version, role kHost, nonce echo).
Status check_hello_ack(const proto::HelloAck& ack, std::string_view our_nonce);

[[nodiscard]] bool has_capability(const std::vector<std::string>& caps, std::string_view cap) noexcept;

}  // namespace grasp::link
