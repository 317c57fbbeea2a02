#include "grasp/testing/blocking_peer.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <utility>

#include "grasp/session/handshake.hpp"
#include "grasp/testing/socket.hpp"

namespace grasp::testing {
namespace {

// The sender ids the two sides' Encoders use (the receiver's replay window keys on them).
constexpr std::uint8_t kResponderLinkId = 0;
constexpr std::uint8_t kInitiatorLinkId = 1;

using Clock = std::chrono::steady_clock;

int ms_left(Clock::time_point until) {
  return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count());
}

}  // namespace

BlockingPeer::BlockingPeer(std::vector<std::uint8_t> psk) : psk_(std::move(psk)) {}

BlockingPeer::BlockingPeer(std::vector<std::uint8_t> psk, Listen l) : psk_(std::move(psk)) {
  // A scripted host answers heartbeats only when the test says so.
  answer_heartbeats = false;
  listen(l.port);
}

BlockingPeer::~BlockingPeer() {
  close();
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

bool BlockingPeer::listen(std::uint16_t port) {
  if (listen_fd_ >= 0) ::close(listen_fd_);
  listen_fd_ = listen_loopback(port);
  port_ = listen_fd_ >= 0 ? local_port(listen_fd_) : 0;
  return listen_fd_ >= 0;
}

bool BlockingPeer::accept(int timeout_ms) {
  if (listen_fd_ < 0) return false;
  const int fd = accept_within(listen_fd_, timeout_ms);
  if (fd < 0) return false;
  close();
  fd_ = fd;
  eof_ = false;
  reset_codecs(kResponderLinkId);
  return true;
}

bool BlockingPeer::connect(std::uint16_t port) {
  close();
  fd_ = connect_loopback(port);
  if (fd_ < 0) return false;
  eof_ = false;
  reset_codecs(kInitiatorLinkId);
  return true;
}

bool BlockingPeer::connect(std::uint16_t port, std::vector<std::uint8_t> psk) {
  psk_ = std::move(psk);
  return connect(port);
}

void BlockingPeer::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void BlockingPeer::reset_codecs(std::uint8_t link_id) {
  link_id_ = link_id;
  tag_ = proto::TagAlgorithm::kHmacSha256;
  session_key_.clear();
  decoder_ = proto::Decoder::create({proto::kDefaultMaxPayload, psk_, nullptr}).value();
  encoder_ = proto::Encoder::create({link_id, psk_, 0, {}}).value();
}

bool BlockingPeer::rekey(const std::string& initiator_nonce, const std::string& responder_nonce, bool poly1305,
                         bool initiator) {
  auto key = session::derive_session_key(psk_, initiator_nonce, responder_nonce);
  if (!key) return false;
  auto keys =
      session::session_codec_keys(psk_, initiator_nonce, responder_nonce, poly1305,
                                  initiator ? session::HandshakeRole::kInitiator : session::HandshakeRole::kResponder);
  if (!keys) return false;
  session_key_ = std::move(*key);
  tag_ = keys->tag;
  decoder_ = proto::Decoder::create({proto::kDefaultMaxPayload, keys->receive, nullptr, keys->tag}).value();
  encoder_ = proto::Encoder::create({link_id_, keys->send, 0, {}, keys->tag}).value();
  return true;
}

bool BlockingPeer::respond_handshake(bool echo_nonce, int timeout_ms) {
  auto hello_raw = recv_type(proto::MessageType::kHello, timeout_ms);
  if (!hello_raw) return false;
  auto hello = proto::parse_hello(hello_raw->payload);
  if (!hello) return false;
  hello_ = *hello;
  proto::HelloAck ack;
  ack.role = proto::Role::kHost;
  ack.robot_name = responder_name;
  ack.nonce = proto::make_nonce();
  ack.peer_nonce = echo_nonce ? hello->nonce : proto::make_nonce();
  if (accept_poly1305 && session::has_capability(hello->capabilities, session::kCapabilityTagPoly1305))
    ack.capabilities.emplace_back(session::kCapabilityTagPoly1305);
  if (!send(ack)) return false;
  const bool poly = session::session_uses_poly1305(hello->capabilities, ack.capabilities);
  if (!rekey(hello->nonce, ack.nonce, poly, /*initiator=*/false)) return false;
  return recv_type(proto::MessageType::kHeartbeat, timeout_ms).has_value();
}

bool BlockingPeer::handshake(const std::string& name, bool as_operator, int timeout_ms) {
  proto::Hello hello;
  hello.role = as_operator ? proto::Role::kHost : proto::Role::kFirmware;
  hello.robot_name = name;
  if (as_operator) hello.capabilities = {std::string(session::kCapabilityOperator)};
  if (offer_poly1305) hello.capabilities.emplace_back(session::kCapabilityTagPoly1305);
  hello.nonce = proto::make_nonce();
  if (!send(hello)) return false;
  auto raw = recv_type(proto::MessageType::kHelloAck, timeout_ms);
  if (!raw) return false;
  auto ack = proto::parse_hello_ack(raw->payload);
  if (!ack || !session::check_hello_ack(*ack, hello.nonce)) return false;
  const bool poly = session::session_uses_poly1305(hello.capabilities, ack->capabilities);
  if (!rekey(hello.nonce, ack->nonce, poly, /*initiator=*/true)) return false;
  return send(proto::HeartbeatMsg{});
}

bool BlockingPeer::send_bytes(const std::vector<std::uint8_t>& bytes) {
  if (record) sent_.insert(sent_.end(), bytes.begin(), bytes.end());
  return fd_ >= 0 && write_all(fd_, bytes.data(), bytes.size());
}

std::vector<std::uint8_t> BlockingPeer::encode(const proto::Message& m) { return proto::encode_message(encoder_, m); }

std::uint32_t BlockingPeer::send_frame(CameraId cam, std::uint64_t capture_us, std::uint16_t w, std::uint16_t h,
                                       const std::vector<std::uint8_t>& jpeg) {
  const std::uint32_t seq = encoder_.next_sequence();
  std::vector<std::uint8_t> out;
  (void)proto::encode_frame_into(encoder_, cam, capture_us, w, h, jpeg, out);
  send_bytes(out);
  return seq;
}

std::optional<Result<proto::RawMessage>> BlockingPeer::recv(int timeout_ms) {
  const auto until = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    if (auto r = decoder_.next()) return r;
    const int left = ms_left(until);
    if (left <= 0 || fd_ < 0) return std::nullopt;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, left) != 1) return std::nullopt;
    std::uint8_t buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      eof_ = true;
      return std::nullopt;
    }
    if (record) received_.insert(received_.end(), buf, buf + n);
    decoder_.feed(buf, static_cast<std::size_t>(n));
  }
}

std::optional<proto::RawMessage> BlockingPeer::recv_type(proto::MessageType type, int timeout_ms) {
  const auto until = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const int left = ms_left(until);
    if (left <= 0) return std::nullopt;
    auto r = recv(left);
    if (!r) return std::nullopt;
    if (!r->ok()) continue;
    if (r->value().header.type == type) return std::move(r->value());
    if (answer_heartbeats && r->value().header.type == proto::MessageType::kHeartbeat) send(proto::HeartbeatMsg{});
  }
}

bool BlockingPeer::wait_closed(int timeout_ms) {
  const auto until = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!eof_) {
    const int left = ms_left(until);
    if (left <= 0) return false;
    recv(left);
  }
  return true;
}

}  // namespace grasp::testing
