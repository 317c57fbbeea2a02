// Session: the handshake's identity and admission paths: keeping the Hello's bytes for the
// responder, the key check (session::Responder), the namesake rule, the session cap, and leaving
// admission control's pending set. Network strand.
#include <spdlog/spdlog.h>

#include "grasp/session/codecs.hpp"
#include "session.hpp"

namespace grasp::host_link {
using detail::now_us;

void Session::leave_pending() {
  if (!pending_) return;
  pending_ = false;
  srv_.admission.on_done(id_);
  c_->sub(&ServerStats::pending_connections);
}

// Before the Hello is handled: the responder needs the Hello's bytes whole (its key depends on the
// name inside), so they are kept, bounded by the largest Hello frame.
bool Session::keep_hello_bytes(std::size_t n) {
  constexpr std::size_t kMaxHelloFrame = proto::kHeaderSize + session::kMaxHelloPayload + 4 + proto::kTagSize;
  if (hello_bytes_.size() + n > kMaxHelloFrame) {
    refuse_handshake(ErrorCode::kTooLarge, "more than " + std::to_string(kMaxHelloFrame) + " bytes before the hello");
    return false;
  }
  hello_bytes_.insert(hello_bytes_.end(), rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(n));
  return true;
}

// A refusal after the Hello verified: signed with the key that Hello was signed with, so its
// client reads the named error instead of a bad tag.
void Session::refuse_verified(const session::Psk& key, ErrorCode code, const std::string& why) {
  auto codecs = session::handshake_codecs(kServerLinkId, key, srv_.cfg.max_payload);
  if (codecs) {
    std::lock_guard<std::mutex> lock(tx_mu_);
    encoder_ = std::move(codecs->encoder);
  }
  responder_.fail();
  spdlog::warn("{}: refused: {}", peer_, why);
  send_error_and_close(code, why);
}

// The namesake rule: a live robot keeps its name; a new connection takes it over only once the
// old session's watchdog has declared it dead. Without this, two robots with one name knock each
// other off in a loop.
bool Session::take_name(const session::Psk& key) {
  auto it = srv_.robots.find(robot_);
  auto old = it == srv_.robots.end() ? nullptr : it->second.lock();
  if (!old || old.get() == this) return true;
  const std::int64_t t = now_us();
  if (!old->declared_dead(t)) {
    c_->add(&ServerStats::names_in_use_refused);
    refuse_verified(key, ErrorCode::kNameInUse, "robot name '" + robot_ + "' is already connected from " + old->peer());
    return false;
  }
  c_->add(&ServerStats::dead_sessions_replaced);
  old->close("declared dead by its watchdog; replaced by a new connection from " + peer_);
  return true;
}

void Session::on_hello() {
  auto accepted = responder_.on_hello(hello_bytes_);
  hello_bytes_ = {};
  if (!accepted) return refuse_handshake(accepted.error().code, accepted.error().message);
  srv_.admission.on_verified(id_);
  operator_ = accepted->operator_connection;
  robot_ = accepted->hello.robot_name;
  if (!operator_ && !take_name(accepted->key)) return;
  if (srv_.authenticated >= srv_.cfg.max_sessions) {
    c_->add(&ServerStats::connections_refused);
    return refuse_verified(accepted->key, ErrorCode::kUnsupported,
                           "server full: " + std::to_string(srv_.authenticated) + " sessions (link.max_sessions)");
  }
  authenticated_ = true;
  ++srv_.authenticated;
  c_->add(&ServerStats::authenticated_sessions);
  {
    auto hs = session::handshake_codecs(kServerLinkId, accepted->key, srv_.cfg.max_payload);
    if (!hs) return refuse_handshake(ErrorCode::kInternal, "handshake codec setup failed");
    std::lock_guard<std::mutex> lock(tx_mu_);
    encoder_ = std::move(hs->encoder);
  }
  send_msg(accepted->ack);
  tag_ = accepted->keys.tag;
  auto codecs = session::session_codecs(kServerLinkId, accepted->keys, srv_.cfg.max_payload);
  if (!codecs) return refuse_handshake(ErrorCode::kInternal, "session codec setup failed");
  if (decoder_.buffered() != 0)
    return refuse_handshake(ErrorCode::kInvalidArgument, "data sent before the handshake answer");
  // The HelloAck still in tx_ was encoded with the PSK encoder: replacing the encoder now is fine.
  {
    std::lock_guard<std::mutex> lock(tx_mu_);
    encoder_ = std::move(codecs->encoder);
  }
  decoder_ = std::move(codecs->decoder);
}

// Another connection with this name may have come up while this one confirmed.
bool Session::name_free_on_up() {
  auto it = srv_.robots.find(robot_);
  auto old = it == srv_.robots.end() ? nullptr : it->second.lock();
  if (!old || old.get() == this || old->declared_dead(now_us())) return true;
  c_->add(&ServerStats::names_in_use_refused);
  send_error_and_close(ErrorCode::kNameInUse, "robot name '" + robot_ + "' is already connected from " + old->peer());
  return false;
}

}  // namespace grasp::host_link
