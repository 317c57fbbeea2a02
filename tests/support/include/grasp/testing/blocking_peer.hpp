#pragma once
// One scripted link peer for tests: a blocking loopback socket speaking the real proto framing
// and the real handshake rules (grasp/session/handshake.hpp), on either side of it.
//
//   initiator (a robot or an operator, against host_link::Server):
//     BlockingPeer robot;  robot.connect(port, psk);  robot.handshake("arm-1");
//   responder (a scripted grasp-host, against link::Client):
//     BlockingPeer host(psk, Listen{});  client.start();  host.accept();  host.respond_handshake();
//
// Every wait is bounded by a timeout (poll() deadlines on a steady clock); a timeout is a test
// failure bound, never the thing waited for. One connection at a time. The peer records every
// byte it sent and read (for replay tests) and can misbehave on purpose: raw bytes, partial
// frames, wrong keys, a stale nonce echo.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::testing {

// Constructor tag: listen on 127.0.0.1:port (0: an ephemeral port) at once.
struct Listen {
  std::uint16_t port = 0;
};

class BlockingPeer {
 public:
  static constexpr int kDefaultTimeoutMs = 5000;

  explicit BlockingPeer(std::vector<std::uint8_t> psk = {});
  BlockingPeer(std::vector<std::uint8_t> psk, Listen listen);
  ~BlockingPeer();
  BlockingPeer(const BlockingPeer&) = delete;
  BlockingPeer& operator=(const BlockingPeer&) = delete;

  // ---- responder side -------------------------------------------------------------------
  bool listen(std::uint16_t port = 0);
  [[nodiscard]] bool bound() const { return listen_fd_ >= 0; }
  [[nodiscard]] std::uint16_t port() const { return port_; }  // the listening port
  // The next connection (closing the current one) within the timeout, with fresh PSK codecs.
  bool accept(int timeout_ms = kDefaultTimeoutMs);
  // The responder's handshake: the Hello -> HelloAck -> rekey -> the initiator's confirming
  // Heartbeat. `echo_nonce` false answers with a wrong peer_nonce (a replayed/stale HelloAck).
  // The session takes a Poly1305 offer only when accept_poly1305 is set; else it stays on
  // HMAC-SHA256 like a host that predates F16.
  bool respond_handshake(bool echo_nonce = true, int timeout_ms = kDefaultTimeoutMs);
  [[nodiscard]] const proto::Hello& hello() const { return hello_; }  // after respond_handshake()

  // ---- initiator side -------------------------------------------------------------------
  bool connect(std::uint16_t port);
  bool connect(std::uint16_t port, std::vector<std::uint8_t> psk);
  // A robot (role fw) or an operator (role host + capability "operator") handshake; lists
  // "tag.chacha20-poly1305" when offer_poly1305 is set. Sends the confirming Heartbeat.
  bool handshake(const std::string& name, bool as_operator = false, int timeout_ms = kDefaultTimeoutMs);

  // ---- either side ----------------------------------------------------------------------
  void close();
  bool send(const proto::Message& m) { return send_bytes(encode(m)); }
  bool send_bytes(const std::vector<std::uint8_t>& bytes);  // recorded in sent()
  std::vector<std::uint8_t> encode(const proto::Message& m);
  // One JPEG frame; returns its header sequence number.
  std::uint32_t send_frame(CameraId cam, std::uint64_t capture_us, std::uint16_t w, std::uint16_t h,
                           const std::vector<std::uint8_t>& jpeg);
  // The next decoded frame (or decode error) within the timeout; nullopt on timeout or close.
  std::optional<Result<proto::RawMessage>> recv(int timeout_ms = kDefaultTimeoutMs);
  // The next message of `type` within the timeout; frames that fail to decode and other types
  // are skipped, heartbeats answered when answer_heartbeats is set.
  std::optional<proto::RawMessage> recv_type(proto::MessageType type, int timeout_ms = kDefaultTimeoutMs);
  // True when the other side closes within the timeout (everything before is read).
  bool wait_closed(int timeout_ms = kDefaultTimeoutMs);

  // Options: set before the handshake.
  bool answer_heartbeats = true;             // recv_type() answers the heartbeats it skips
  bool offer_poly1305 = false;               // initiator: list "tag.chacha20-poly1305" in the Hello
  bool accept_poly1305 = false;              // responder: take that offer when the Hello lists it
  std::string responder_name = "fake-host";  // the HelloAck's robot_name
  bool record = true;                        // keep sent() / received(); off for long runs (memory)

  [[nodiscard]] proto::TagAlgorithm tag() const { return tag_; }                               // after a handshake
  [[nodiscard]] const std::vector<std::uint8_t>& session_key() const { return session_key_; }  // K
  [[nodiscard]] const std::vector<std::uint8_t>& sent() const { return sent_; }
  [[nodiscard]] const std::vector<std::uint8_t>& received() const { return received_; }  // every byte read
  [[nodiscard]] bool eof() const { return eof_; }
  [[nodiscard]] int fd() const { return fd_; }
  proto::Decoder& decoder() { return decoder_; }

 private:
  void reset_codecs(std::uint8_t link_id);
  bool rekey(const std::string& initiator_nonce, const std::string& responder_nonce, bool poly1305, bool initiator);

  std::vector<std::uint8_t> psk_;
  std::vector<std::uint8_t> session_key_;
  proto::TagAlgorithm tag_ = proto::TagAlgorithm::kHmacSha256;
  int listen_fd_ = -1;
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::uint8_t link_id_ = 0;
  bool eof_ = false;
  proto::Decoder decoder_;
  proto::Encoder encoder_;
  proto::Hello hello_;
  std::vector<std::uint8_t> sent_;
  std::vector<std::uint8_t> received_;
};

}  // namespace grasp::testing
