#include "grasp/session/initiator.hpp"

#include <string>
#include <utility>
#include <variant>

namespace grasp::session {

proto::Hello Initiator::begin(std::int64_t now_us, std::string nonce) {
  nonce_ = std::move(nonce);
  deadline_us_ = now_us + cfg_.timeout_ms * 1000;
  state_ = State::kAwaitingAck;
  proto::Hello hello;
  hello.role = cfg_.role;
  hello.robot_name = cfg_.name;
  hello.capabilities = cfg_.capabilities;
  hello.nonce = nonce_;
  return hello;
}

Result<Established> Initiator::on_message(const proto::Message& message) {
  if (const auto* ack = std::get_if<proto::HelloAck>(&message)) return on_hello_ack(*ack);
  if (state_ != State::kAwaitingAck) {
    return failed(make_error(ErrorCode::kInvalidArgument, "handshake: not awaiting an answer"));
  }
  if (const auto* err = std::get_if<proto::ErrorMsg>(&message)) {
    return failed(
        make_error(err->code, "peer refused the session: " + std::string(to_string(err->code)) + ": " + err->message));
  }
  return failed(make_error(ErrorCode::kInvalidArgument, "handshake: expected hello_ack, got " +
                                                            std::string(proto::to_string(proto::type_of(message)))));
}

Result<Established> Initiator::on_hello_ack(const proto::HelloAck& ack) {
  // Only the answer to the attempt in progress counts: a second HelloAck (replayed into an
  // established session) is refused like any other stale answer.
  if (state_ != State::kAwaitingAck) {
    return failed(make_error(ErrorCode::kReplay, "handshake: hello_ack while not awaiting one"));
  }
  if (auto s = check_hello_ack(ack, nonce_); !s) {
    return failed(make_error(s.error().code, "handshake: " + s.error().message));
  }
  // Our Hello listed cfg_.capabilities: only a tag offered there may be taken.
  const bool poly = session_uses_poly1305(cfg_.capabilities, ack.capabilities);
  auto keys = session_codec_keys(cfg_.psk, nonce_, ack.nonce, poly, HandshakeRole::kInitiator);
  if (!keys) return failed(make_error(keys.error().code, "handshake: " + keys.error().message));
  state_ = State::kEstablished;
  return Established{std::move(*keys), ack};
}

}  // namespace grasp::session
