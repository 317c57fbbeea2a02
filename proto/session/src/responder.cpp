#include "grasp/session/responder.hpp"

#include <string>
#include <utility>

namespace grasp::session {

namespace {

// The one frame in `frame`, decoded with `key` (empty: tags not checked).
Result<proto::RawMessage> decode_one(std::span<const std::uint8_t> frame, const Psk& key) {
  auto dec = proto::Decoder::create({kMaxHelloPayload, key, nullptr});
  if (!dec) return dec.error();
  if (dec->feed(frame) != frame.size()) return make_error(ErrorCode::kTooLarge, "hello: frame too large");
  auto r = dec->next();
  if (!r) return make_error(ErrorCode::kTruncated, "hello: incomplete frame");
  if (!r->ok()) return r->error();
  if (dec->buffered() != 0) return make_error(ErrorCode::kInvalidArgument, "hello: data after the hello");
  return std::move(r->value());
}

}  // namespace

Responder::Responder(ResponderConfig cfg, std::int64_t accepted_us) : cfg_(std::move(cfg)), accepted_us_(accepted_us) {
  if (cfg_.keys.is_unsigned() && !cfg_.psk.empty()) cfg_.keys = KeyRing::shared(cfg_.psk);
  if (cfg_.keys.mode() == KeyRing::Mode::kShared) error_key_ = cfg_.keys.key_for(KeyScope::kRobot, "").value();
}

Result<Accepted> Responder::on_hello(std::span<const std::uint8_t> frame, std::string nonce) {
  auto fail_with = [this](ErrorCode code, std::string why) -> Result<Accepted> {
    state_ = State::kFailed;
    return make_error(code, std::move(why));
  };
  if (state_ != State::kAwaitingHello) return fail_with(ErrorCode::kInvalidArgument, "hello: not expected now");
  auto raw = decode_one(frame, {});
  if (!raw) return fail_with(raw.error().code, raw.error().message);
  if (raw->header.type != proto::MessageType::kHello) {
    return fail_with(ErrorCode::kInvalidArgument,
                     std::string("expected hello, got ") + std::string(proto::to_string(raw->header.type)));
  }
  auto hello = proto::parse_hello(raw->payload);
  if (!hello) return fail_with(hello.error().code, hello.error().message);
  if (auto s = check_hello(*hello); !s) return fail_with(s.error().code, s.error().message);
  Accepted out;
  if (hello->role == proto::Role::kHost) {
    if (!has_capability(hello->capabilities, kCapabilityOperator)) {
      return fail_with(ErrorCode::kInvalidArgument,
                       "hello.role: \"host\" is only accepted with capability \"operator\"");
    }
    out.operator_connection = true;
  }
  // The key this role and name must hold, and the Hello's tag under it.
  const KeyScope scope = out.operator_connection ? KeyScope::kOperator : KeyScope::kRobot;
  auto key = cfg_.keys.key_for(scope, hello->robot_name);
  if (!key) return fail_with(ErrorCode::kBadAuth, "hello: " + key.error().message);
  if (!key->empty()) {
    auto verified = decode_one(frame, *key);
    if (!verified || !verified->authenticated) {
      const std::string who =
          out.operator_connection ? std::string("the operator key") : "the key of robot '" + hello->robot_name + "'";
      return fail_with(ErrorCode::kBadAuth, "hello: not signed with " + who);
    }
  }
  out.ack.role = proto::Role::kHost;
  out.ack.robot_name = cfg_.name;
  out.ack.capabilities = cfg_.capabilities;
  if (cfg_.take_poly1305 && has_capability(hello->capabilities, kCapabilityTagPoly1305)) {
    out.ack.capabilities.emplace_back(kCapabilityTagPoly1305);
  }
  const bool poly = session_uses_poly1305(hello->capabilities, out.ack.capabilities);
  out.ack.nonce = std::move(nonce);
  out.ack.peer_nonce = hello->nonce;
  auto keys = session_codec_keys(*key, hello->nonce, out.ack.nonce, poly, HandshakeRole::kResponder);
  if (!keys) return fail_with(keys.error().code, keys.error().message);
  out.keys = std::move(*keys);
  out.key = std::move(*key);
  out.hello = std::move(*hello);
  state_ = State::kConfirming;
  return out;
}

bool Responder::on_confirmed() noexcept {
  if (state_ != State::kConfirming) return false;
  state_ = State::kUp;
  return true;
}

}  // namespace grasp::session
