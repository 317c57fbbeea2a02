#include "grasp/session/codecs.hpp"

#include <vector>

namespace grasp::session {

Result<Codecs> handshake_codecs(std::uint8_t link_id, std::span<const std::uint8_t> psk, std::uint32_t max_payload) {
  const std::vector<std::uint8_t> key(psk.begin(), psk.end());
  auto enc = proto::Encoder::create({link_id, key, 0, {}});
  if (!enc) return enc.error();
  auto dec = proto::Decoder::create({max_payload, key, nullptr});
  if (!dec) return dec.error();
  return Codecs{std::move(*enc), std::move(*dec)};
}

Result<Codecs> hello_codecs(std::uint8_t link_id, std::span<const std::uint8_t> error_key) {
  auto enc = proto::Encoder::create({link_id, std::vector<std::uint8_t>(error_key.begin(), error_key.end()), 0, {}});
  if (!enc) return enc.error();
  auto dec = proto::Decoder::create({kMaxHelloPayload, {}, nullptr});
  if (!dec) return dec.error();
  return Codecs{std::move(*enc), std::move(*dec)};
}

Result<Codecs> session_codecs(std::uint8_t link_id, const SessionCodecKeys& keys, std::uint32_t max_payload) {
  auto enc = proto::Encoder::create({link_id, keys.send, 0, {}, keys.tag});
  if (!enc) return enc.error();
  auto dec = proto::Decoder::create({max_payload, keys.receive, nullptr, keys.tag});
  if (!dec) return dec.error();
  return Codecs{std::move(*enc), std::move(*dec)};
}

}  // namespace grasp::session
