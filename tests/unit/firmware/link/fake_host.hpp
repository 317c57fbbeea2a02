#pragma once
// A scripted grasp-host for the client tests: POSIX sockets with poll() deadlines (every wait is
// bounded), the real proto codec and the real handshake rules. One connection at a time.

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

class FakeHost {
 public:
  explicit FakeHost(std::vector<std::uint8_t> psk, std::uint16_t port = 0) : psk_(std::move(psk)) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    bound_ = ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && ::listen(listen_fd_, 4) == 0;
    socklen_t len = sizeof a;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~FakeHost() {
    close_peer();
    if (listen_fd_ >= 0) ::close(listen_fd_);
  }
  FakeHost(const FakeHost&) = delete;
  FakeHost& operator=(const FakeHost&) = delete;

  [[nodiscard]] bool bound() const { return bound_; }
  [[nodiscard]] std::uint16_t port() const { return port_; }

  bool accept(int timeout_ms = 5000) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return false;
    close_peer();
    fd_ = ::accept(listen_fd_, nullptr, nullptr);
    if (fd_ < 0) return false;
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    decoder_ = proto::Decoder::create({proto::kDefaultMaxPayload, psk_, nullptr}).value();
    encoder_ = proto::Encoder::create({0, psk_, 0, {}}).value();
    return true;
  }

  void close_peer() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  // The next decoded frame (or error) within the timeout; nullopt on timeout or peer close.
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
      if (n <= 0) return std::nullopt;
      decoder_.feed(buf, static_cast<std::size_t>(n));
    }
  }

  // The next message of `type`, skipping others (heartbeats, telemetry) within the timeout.
  std::optional<proto::RawMessage> recv_type(proto::MessageType type, int timeout_ms = 5000) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto r = recv(static_cast<int>(left.count()));
      if (!r) return std::nullopt;
      if (r->ok() && r->value().header.type == type) return std::move(r->value());
    }
  }

  bool send(const proto::Message& m) { return send_bytes(proto::encode_message(encoder_, m)); }
  bool send_bytes(const std::vector<std::uint8_t>& bytes) {
    std::size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return false;
      off += static_cast<std::size_t>(n);
    }
    return true;
  }

  // Host side of the handshake: Hello -> HelloAck -> rekey -> the client's confirming Heartbeat.
  // `echo_nonce` false sends a wrong peer_nonce (a replayed/stale answer).
  bool handshake(bool echo_nonce = true, int timeout_ms = 5000) {
    auto hello_raw = recv_type(proto::MessageType::kHello, timeout_ms);
    if (!hello_raw) return false;
    auto hello = proto::parse_hello(hello_raw->payload);
    if (!hello) return false;
    hello_ = *hello;
    proto::HelloAck ack;
    ack.role = proto::Role::kHost;
    ack.robot_name = "fake-host";
    ack.nonce = proto::make_nonce();
    ack.peer_nonce = echo_nonce ? hello->nonce : proto::make_nonce();
    if (!send(ack)) return false;
    auto key = derive_session_key(psk_, hello->nonce, ack.nonce);
    if (!key) return false;
    decoder_ = proto::Decoder::create({proto::kDefaultMaxPayload, *key, nullptr}).value();
    encoder_ = proto::Encoder::create({0, *key, 0, {}}).value();
    return recv_type(proto::MessageType::kHeartbeat, timeout_ms).has_value();
  }

  [[nodiscard]] const proto::Hello& hello() const { return hello_; }
  proto::Decoder& decoder() { return decoder_; }

 private:
  std::vector<std::uint8_t> psk_;
  int listen_fd_ = -1;
  int fd_ = -1;
  bool bound_ = false;
  std::uint16_t port_ = 0;
  proto::Decoder decoder_;
  proto::Encoder encoder_;
  proto::Hello hello_;
};

}  // namespace grasp::link::testing
