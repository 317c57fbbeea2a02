#include "grasp/session/responder.hpp"

#include <string>
#include <utility>

namespace grasp::session {

Result<Accepted> Responder::on_hello(const proto::RawMessage& raw, std::string nonce) {
  auto fail_with = [this](ErrorCode code, std::string why) -> Result<Accepted> {
    state_ = State::kFailed;
    return make_error(code, std::move(why));
  };
  if (state_ != State::kAwaitingHello) return fail_with(ErrorCode::kInvalidArgument, "hello: not expected now");
  if (raw.header.type != proto::MessageType::kHello) {
    return fail_with(ErrorCode::kInvalidArgument,
                     std::string("expected hello, got ") + std::string(proto::to_string(raw.header.type)));
  }
  auto hello = proto::parse_hello(raw.payload);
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
  out.ack.role = proto::Role::kHost;
  out.ack.robot_name = cfg_.name;
  out.ack.capabilities = cfg_.capabilities;
  if (cfg_.take_poly1305 && has_capability(hello->capabilities, kCapabilityTagPoly1305)) {
    out.ack.capabilities.emplace_back(kCapabilityTagPoly1305);
  }
  const bool poly = session_uses_poly1305(hello->capabilities, out.ack.capabilities);
  out.ack.nonce = std::move(nonce);
  out.ack.peer_nonce = hello->nonce;
  auto keys = session_codec_keys(cfg_.psk, hello->nonce, out.ack.nonce, poly, HandshakeRole::kResponder);
  if (!keys) return fail_with(keys.error().code, keys.error().message);
  out.keys = std::move(*keys);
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
