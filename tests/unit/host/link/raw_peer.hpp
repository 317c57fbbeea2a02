#pragma once
// A scripted client of grasp-host's link server for tests: POSIX sockets, poll() deadlines (every
// wait is bounded), the real proto codec and handshake rules, and a record of every byte it sent
// (for replay tests). It can also misbehave on purpose: raw bytes, partial frames, wrong keys.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/session/handshake.hpp"

namespace grasp::link::testing {
using namespace grasp::session;  // NOLINT: the handshake vocabulary, test-only

class RawPeer {
 public:
  RawPeer() = default;
  ~RawPeer() { close(); }
  RawPeer(const RawPeer&) = delete;
  RawPeer& operator=(const RawPeer&) = delete;

  bool connect(std::uint16_t port, std::vector<std::uint8_t> psk) {
    psk_ = std::move(psk);
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return false;
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    decoder_ = proto::Decoder::create({proto::kDefaultMaxPayload, psk_, nullptr}).value();
    encoder_ = proto::Encoder::create({1, psk_, 0, {}}).value();
    return true;
  }

  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  bool send_bytes(const std::vector<std::uint8_t>& bytes) {
    sent_.insert(sent_.end(), bytes.begin(), bytes.end());
    std::size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return false;
      off += static_cast<std::size_t>(n);
    }
    return true;
  }
  bool send(const proto::Message& m) { return send_bytes(encode(m)); }
  std::vector<std::uint8_t> encode(const proto::Message& m) { return proto::encode_message(encoder_, m); }

  std::optional<Result<proto::RawMessage>> recv(int timeout_ms = 5000) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      if (auto r = decoder_.next()) return r;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0 || fd_ < 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) != 1) return std::nullopt;
      std::uint8_t buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        eof_ = true;
        return std::nullopt;
      }
      received_.insert(received_.end(), buf, buf + n);
      decoder_.feed(buf, static_cast<std::size_t>(n));
    }
  }

  // The next message of `type`; heartbeats and other types are skipped (answered when asked).
  std::optional<proto::RawMessage> recv_type(proto::MessageType type, int timeout_ms = 5000) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto r = recv(static_cast<int>(left.count()));
      if (!r) return std::nullopt;
      if (!r->ok()) continue;
      if (r->value().header.type == type) return std::move(r->value());
      if (answer_heartbeats && r->value().header.type == proto::MessageType::kHeartbeat) send(proto::HeartbeatMsg{});
    }
  }

  // True when the server closes the connection within the timeout (everything before is read).
  bool wait_closed(int timeout_ms = 5000) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (!eof_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      recv(static_cast<int>(left.count()));
    }
    return true;
  }

  // Robot (role fw) or operator (role host + capability "operator") handshake.
  bool handshake(const std::string& name, bool as_operator = false, int timeout_ms = 5000) {
    proto::Hello hello;
    hello.role = as_operator ? proto::Role::kHost : proto::Role::kFirmware;
    hello.robot_name = name;
    if (as_operator) hello.capabilities = {std::string(kCapabilityOperator)};
    if (offer_poly1305) hello.capabilities.emplace_back(kCapabilityTagPoly1305);
    hello.nonce = proto::make_nonce();
    if (!send(hello)) return false;
    auto raw = recv_type(proto::MessageType::kHelloAck, timeout_ms);
    if (!raw) return false;
    auto ack = proto::parse_hello_ack(raw->payload);
    if (!ack || !check_hello_ack(*ack, hello.nonce)) return false;
    auto key = derive_session_key(psk_, hello.nonce, ack->nonce);
    if (!key) return false;
    session_key_ = *key;
    const bool poly = session_uses_poly1305(hello.capabilities, ack->capabilities);
    auto keys = session_codec_keys(psk_, hello.nonce, ack->nonce, poly, HandshakeRole::kInitiator);
    if (!keys) return false;
    tag_ = keys->tag;
    decoder_ = proto::Decoder::create({proto::kDefaultMaxPayload, keys->receive, nullptr, keys->tag}).value();
    encoder_ = proto::Encoder::create({1, keys->send, 0, {}, keys->tag}).value();
    return send(proto::HeartbeatMsg{});
  }

  // One JPEG frame; returns its header sequence number.
  std::uint32_t send_frame(CameraId cam, std::uint64_t capture_us, std::uint16_t w, std::uint16_t h,
                           const std::vector<std::uint8_t>& jpeg) {
    const std::uint32_t seq = encoder_.next_sequence();
    std::vector<std::uint8_t> out;
    (void)proto::encode_frame_into(encoder_, cam, capture_us, w, h, jpeg, out);
    send_bytes(out);
    return seq;
  }

  bool answer_heartbeats = true;
  bool offer_poly1305 = false;                                    // list "tag.chacha20-poly1305" in the Hello
  [[nodiscard]] proto::TagAlgorithm tag() const { return tag_; }  // after handshake()
  [[nodiscard]] const std::vector<std::uint8_t>& session_key() const { return session_key_; }  // K
  [[nodiscard]] const std::vector<std::uint8_t>& sent() const { return sent_; }
  [[nodiscard]] const std::vector<std::uint8_t>& received() const { return received_; }  // every byte read
  [[nodiscard]] bool eof() const { return eof_; }
  [[nodiscard]] int fd() const { return fd_; }

 private:
  std::vector<std::uint8_t> psk_;
  std::vector<std::uint8_t> session_key_;
  proto::TagAlgorithm tag_ = proto::TagAlgorithm::kHmacSha256;
  int fd_ = -1;
  bool eof_ = false;
  proto::Decoder decoder_;
  proto::Encoder encoder_;
  std::vector<std::uint8_t> sent_;
  std::vector<std::uint8_t> received_;
};

}  // namespace grasp::link::testing
