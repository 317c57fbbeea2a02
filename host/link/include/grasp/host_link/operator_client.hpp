#pragma once
// The operator side of the link (`grasp-host task "<instruction>" --robot NAME`): connect to a
// running `grasp-host serve`, handshake with role "host" + capability "operator" naming the
// robot, send one Task, and wait for the server's answer (Error message with code ok = sent to
// the robot, not_found = no such robot connected). Blocking, with one overall timeout. The
// handshake is session::Initiator's, the robot's client's too: it offers ChaCha20-Poly1305 tags
// (PROTOCOL.md F16) unless told not to.

#include <cstdint>
#include <string>
#include <vector>

#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::host_link {

struct OperatorOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 7700;
  std::string robot;
  std::vector<std::uint8_t> psk;
  std::int64_t timeout_ms = 5'000;  // the whole conversation
  bool offer_poly1305 = true;       // false: HMAC-SHA256 tags whatever the server takes
};

// ok: the server confirmed it sent the task; else the server's refusal or a link error.
// `negotiated` (optional): the tag algorithm of the session, set once the handshake completed.
Status send_operator_task(const OperatorOptions& options, const proto::TaskMsg& task,
                          proto::TagAlgorithm* negotiated = nullptr);

}  // namespace grasp::host_link
