#pragma once
// The responder's side of the link handshake (grasp-host serve), as a pure state machine: no
// sockets, no timers. handshake.hpp has the protocol.
//
//   Responder(cfg, accepted_us)
//   on_hello(the bytes of the first frame received): the responder decodes the Hello itself,
//       picks the key its role and robot_name must hold (cfg.keys, keys.hpp) and checks the
//       Hello's tag under that key. (The key depends on the name inside the Hello, so the
//       adapter frames the bytes with hello_codecs() -- no key -- and hands them over whole.)
//       -> Accepted: send accepted.ack signed with accepted.key, then switch to
//          session_codecs(accepted.keys) (nothing else is sent in between)
//       -> an error: send it as an Error message (signed with error_key()) and close
//   on_confirmed(): the first frame that authenticated under the session keys arrived (the
//       initiator's key confirmation); the session is up. Any bad frame before it: fail().
//   expired(now_us): not up within timeout_ms of the connection being accepted.
//
// The role rules: role "fw" opens a robot session named by robot_name and must hold that robot's
// key; role "host" is accepted only with the capability "operator", must hold the operator key
// and opens an operator session for the robot it names.
//
// Key possession is proven both ways without trusting the Hello's tag alone (a recorded Hello
// replays with a good tag): the initiator's confirmation is the first frame under K, which needs
// the key and the responder's fresh nonce; the HelloAck carries the initiator's nonce under the
// key.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/session/handshake.hpp"
#include "grasp/session/keys.hpp"

namespace grasp::session {

struct ResponderConfig {
  std::string name;               // HelloAck.robot_name: this host
  KeyRing keys;                   // who holds which key; unsigned: `psk` is one shared key (or none)
  std::vector<std::uint8_t> psk;  // the shared key when `keys` is left unsigned; empty: unsigned link
  std::vector<std::string> capabilities = {std::string(kCapabilityTasks), "detections", "similarity"};
  bool take_poly1305 = true;        // take a Hello's F16 offer (cheaper on the Pi)
  std::int64_t timeout_ms = 2'000;  // accepted -> session up
};

struct Accepted {
  proto::HelloAck ack;    // to send signed with `key`
  Psk key;                // the key the Hello's role and name hold (empty: unsigned link)
  SessionCodecKeys keys;  // to switch to right after
  proto::Hello hello;     // the initiator's Hello
  bool operator_connection = false;
};

class Responder {
 public:
  enum class State : std::uint8_t { kAwaitingHello, kConfirming, kUp, kFailed };

  Responder(ResponderConfig cfg, std::int64_t accepted_us);

  // The bytes of the first frame of the connection (exactly one frame). `nonce` must be fresh
  // (proto::make_nonce()); tests pin it. Errors: kBadAuth (no such key, or not signed with it),
  // the Hello's own parse/check errors, the role rules.
  Result<Accepted> on_hello(std::span<const std::uint8_t> frame, std::string nonce);
  Result<Accepted> on_hello(std::span<const std::uint8_t> frame) { return on_hello(frame, proto::make_nonce()); }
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
  // The key a refusal before a verified Hello is signed with: the shared key in the shared mode
  // (every peer holds it), else none (an unsigned Error: we never sign text for an unverified peer).
  [[nodiscard]] const Psk& error_key() const noexcept { return error_key_; }

 private:
  ResponderConfig cfg_;
  Psk error_key_;
  std::int64_t accepted_us_;
  State state_ = State::kAwaitingHello;
};

}  // namespace grasp::session
