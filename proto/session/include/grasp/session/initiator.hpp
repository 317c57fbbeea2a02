#pragma once
// The initiator's side of the link handshake (the robot's client, an operator), as a pure state
// machine: no sockets, no timers. The adapter sends what it is given, feeds in what it receives
// and passes the time in; handshake.hpp has the protocol and why it is shaped this way.
//
//   begin(now_us) -> the Hello to send under handshake_codecs(psk)
//   on_message(first message received) -> Established: switch to session_codecs(keys), then send
//                                         confirmation() first (the responder's session goes up
//                                         on it); an error: close and retry later
//   expired(now_us): no answer by deadline_us()
//
// A new begin() starts a new attempt with a fresh nonce, so an answer to an earlier attempt
// (stale or replayed) fails the nonce echo.

#include <cstdint>
#include <string>
#include <vector>

#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/session/handshake.hpp"

namespace grasp::session {

struct InitiatorConfig {
  proto::Role role = proto::Role::kFirmware;  // kHost (with kCapabilityOperator) for an operator
  std::string name;                           // Hello.robot_name: this robot, or the robot an operator commands
  std::vector<std::string> capabilities;      // offered; kCapabilityTagPoly1305 offers F16 tags
  std::vector<std::uint8_t> psk;              // empty: unsigned link
  std::int64_t timeout_ms = 2'000;            // Hello sent -> HelloAck received
};

// A completed handshake.
struct Established {
  SessionCodecKeys keys;  // keys.tag: the negotiated tag algorithm
  proto::HelloAck ack;    // the responder's answer (its name, capabilities)
};

class Initiator {
 public:
  enum class State : std::uint8_t { kIdle, kAwaitingAck, kEstablished, kFailed };

  explicit Initiator(InitiatorConfig cfg) : cfg_(std::move(cfg)) {}

  // Starts an attempt at now_us: the Hello to send. `nonce` must be fresh (proto::make_nonce());
  // tests pin it.
  proto::Hello begin(std::int64_t now_us, std::string nonce);
  proto::Hello begin(std::int64_t now_us) { return begin(now_us, proto::make_nonce()); }

  // The first message received after the Hello. A HelloAck that echoes our nonce gives the
  // session keys; an Error is the responder's refusal (its code); anything else fails. Every
  // failure leaves the machine in kFailed until the next begin().
  Result<Established> on_message(const proto::Message& message);
  Result<Established> on_hello_ack(const proto::HelloAck& ack);
  // The adapter's own failure during the attempt (I/O, timeout, bad bytes).
  void fail() noexcept { state_ = State::kFailed; }

  // The first frame to send under the session keys (key confirmation).
  [[nodiscard]] static proto::HeartbeatMsg confirmation(std::uint64_t uptime_us) noexcept {
    return proto::HeartbeatMsg{uptime_us};
  }

  [[nodiscard]] State state() const noexcept { return state_; }
  [[nodiscard]] std::int64_t deadline_us() const noexcept { return deadline_us_; }
  // Awaiting the answer and now_us is past the deadline.
  [[nodiscard]] bool expired(std::int64_t now_us) const noexcept {
    return state_ == State::kAwaitingAck && now_us >= deadline_us_;
  }
  [[nodiscard]] const std::string& nonce() const noexcept { return nonce_; }
  [[nodiscard]] const InitiatorConfig& config() const noexcept { return cfg_; }

 private:
  Result<Established> failed(Error e) {
    state_ = State::kFailed;
    return e;
  }

  InitiatorConfig cfg_;
  State state_ = State::kIdle;
  std::string nonce_;
  std::int64_t deadline_us_ = 0;
};

}  // namespace grasp::session
