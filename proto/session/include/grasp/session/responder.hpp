#pragma once
// The responder's side of the link handshake (grasp-host serve), as a pure state machine: no
// sockets, no timers. handshake.hpp has the protocol.
//
//   Responder(cfg, accepted_us)
//   on_hello(first frame received, under handshake_codecs(psk))
//       -> Accepted: send accepted.ack under the PSK codecs, then switch to
//          session_codecs(accepted.keys) (nothing else is sent in between)
//       -> an error: send it as an Error message and close
//   on_confirmed(): the first frame that authenticated under the session keys arrived (the
//       initiator's key confirmation); the session is up. Any bad frame before it: fail().
//   expired(now_us): not up within timeout_ms of the connection being accepted.
//
// The role rules: role "fw" opens a robot session named by robot_name; role "host" is accepted
// only with the capability "operator" and opens an operator session for the robot it names.

#include <cstdint>
#include <string>
#include <vector>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/session/handshake.hpp"

namespace grasp::session {

struct ResponderConfig {
  std::string name;               // HelloAck.robot_name: this host
  std::vector<std::uint8_t> psk;  // empty: unsigned link
  std::vector<std::string> capabilities = {std::string(kCapabilityTasks), "detections", "similarity"};
  bool take_poly1305 = true;        // take a Hello's F16 offer (cheaper on the Pi)
  std::int64_t timeout_ms = 2'000;  // accepted -> session up
};

struct Accepted {
  proto::HelloAck ack;    // to send under the PSK codecs
  SessionCodecKeys keys;  // to switch to right after
  proto::Hello hello;     // the initiator's Hello
  bool operator_connection = false;
};

class Responder {
 public:
  enum class State : std::uint8_t { kAwaitingHello, kConfirming, kUp, kFailed };

  Responder(ResponderConfig cfg, std::int64_t accepted_us) : cfg_(std::move(cfg)), accepted_us_(accepted_us) {}

  // The first frame of the connection. `nonce` must be fresh (proto::make_nonce()); tests pin it.
  Result<Accepted> on_hello(const proto::RawMessage& raw, std::string nonce);
  Result<Accepted> on_hello(const proto::RawMessage& raw) { return on_hello(raw, proto::make_nonce()); }
  // The key confirmation arrived (any frame authenticated under the session keys).
  // False unless the machine was waiting for it.
  bool on_confirmed() noexcept;
  // The adapter's own failure before the session came up (bad bytes, I/O).
  void fail() noexcept {
    if (state_ != State::kUp) state_ = State::kFailed;
  }

  [[nodiscard]] State state() const noexcept { return state_; }
  [[nodiscard]] bool up() const noexcept { return state_ == State::kUp; }
  [[nodiscard]] std::int64_t deadline_us() const noexcept { return accepted_us_ + cfg_.timeout_ms * 1000; }
  // Not up and now_us is past the deadline.
  [[nodiscard]] bool expired(std::int64_t now_us) const noexcept {
    return state_ != State::kUp && now_us > deadline_us();
  }
  [[nodiscard]] std::int64_t accepted_us() const noexcept { return accepted_us_; }
  [[nodiscard]] const ResponderConfig& config() const noexcept { return cfg_; }

 private:
  ResponderConfig cfg_;
  std::int64_t accepted_us_;
  State state_ = State::kAwaitingHello;
};

}  // namespace grasp::session
