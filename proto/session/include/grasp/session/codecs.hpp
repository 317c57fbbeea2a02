#pragma once
// The Encoder/Decoder pair of one connection, before and after the handshake (both daemons and
// the operator client build them the same way, so they stay byte-compatible).

#include <cstdint>
#include <span>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/session/handshake.hpp"

namespace grasp::session {

struct Codecs {
  proto::Encoder encoder;
  proto::Decoder decoder;
};

// For the Hello and the HelloAck: HMAC-SHA256 with the PSK (F10), both ways.
Result<Codecs> handshake_codecs(std::uint8_t link_id, std::span<const std::uint8_t> psk, std::uint32_t max_payload);
// The responder's codecs before it knows which key the peer holds: a keyless Decoder (tags are
// checked by Responder::on_hello) bounded to kMaxHelloPayload, and an Encoder signing with
// `error_key` (Responder::error_key()) for a refusal.
Result<Codecs> hello_codecs(std::uint8_t link_id, std::span<const std::uint8_t> error_key);
// For every later frame: the keys and tag the handshake yielded.
Result<Codecs> session_codecs(std::uint8_t link_id, const SessionCodecKeys& keys, std::uint32_t max_payload);

}  // namespace grasp::session
