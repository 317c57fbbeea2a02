// The initiator and responder state machines against each other in memory: every message goes
// through the real Encoder/Decoder pair each side would use on the wire.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "grasp/session/codecs.hpp"
#include "grasp/session/initiator.hpp"
#include "grasp/session/responder.hpp"

namespace grasp::session {
namespace {

const std::vector<std::uint8_t> kPsk(32, 0x42);
constexpr std::uint32_t kMaxPayload = 1 << 20;
constexpr std::int64_t kT0_us = 1'000'000;
const std::vector<std::string> kRobotCaps = {"frames.jpeg", "tasks", std::string(kCapabilityTagPoly1305)};

// One side's codecs; `send` encodes a message and `deliver` decodes it on the other side.
struct End {
  Codecs codecs;
  static End handshake(std::uint8_t link_id, const std::vector<std::uint8_t>& psk) {
    return End{handshake_codecs(link_id, psk, kMaxPayload).value()};
  }
};

Result<proto::RawMessage> deliver(End& from, End& to, const proto::Message& m) {
  to.codecs.decoder.feed(proto::encode_message(from.codecs.encoder, m));
  auto r = to.codecs.decoder.next();
  if (!r) return make_error(ErrorCode::kInternal, "nothing decoded");
  return *r;
}

struct Pair {
  InitiatorConfig icfg;
  ResponderConfig rcfg;
  std::optional<Initiator> initiator;
  std::optional<Responder> responder;
  std::optional<End> i_end, r_end;

  Pair() {
    icfg.name = "pi-1";
    icfg.capabilities = kRobotCaps;
    icfg.psk = kPsk;
    icfg.timeout_ms = 500;
    rcfg.name = "grasp-host";
    rcfg.psk = kPsk;
    rcfg.timeout_ms = 800;
  }
  void start() {
    initiator.emplace(icfg);
    responder.emplace(rcfg, kT0_us);
    i_end = End::handshake(1, icfg.psk);
    r_end = End::handshake(0, rcfg.psk);
  }
  // Hello -> responder: the frame's bytes, which the responder decodes and checks itself.
  Result<std::vector<std::uint8_t>> send_hello(const std::string& nonce = "00112233445566778899aabbccddeeff") {
    return proto::encode_message(i_end->codecs.encoder, initiator->begin(kT0_us, nonce));
  }
  // The whole exchange; ok: both sides switched to their session keys and the confirmation
  // authenticated.
  Result<Established> run() {
    start();
    auto raw_hello = send_hello();
    if (!raw_hello) return raw_hello.error();
    auto accepted = responder->on_hello(*raw_hello, "ffeeddccbbaa99887766554433221100");
    if (!accepted) return accepted.error();
    r_end = End::handshake(0, accepted->key);  // the HelloAck is signed with the key the Hello's name holds
    auto raw_ack = deliver(*r_end, *i_end, accepted->ack);
    if (!raw_ack) return raw_ack.error();
    auto ack_msg = proto::parse_message(*raw_ack);
    if (!ack_msg) return ack_msg.error();
    auto est = initiator->on_message(*ack_msg);
    if (!est) return est.error();
    i_end = End{session_codecs(1, est->keys, kMaxPayload).value()};
    r_end = End{session_codecs(0, accepted->keys, kMaxPayload).value()};
    auto confirm = deliver(*i_end, *r_end, Initiator::confirmation(5));
    if (!confirm) return confirm.error();
    if (!confirm->authenticated && !rcfg.psk.empty()) return make_error(ErrorCode::kBadAuth, "not authenticated");
    if (!responder->on_confirmed()) return make_error(ErrorCode::kInternal, "responder not confirming");
    // And the responder's first frame reaches the initiator under the session keys.
    auto back = deliver(*r_end, *i_end, proto::HeartbeatMsg{7});
    if (!back) return back.error();
    return est;
  }
};

TEST(HandshakeFsm, BothOfferingPoly1305NegotiateItAndTheSessionCarriesFrames) {
  Pair p;
  auto est = p.run();
  ASSERT_TRUE(est) << est.error().describe();
  EXPECT_EQ(est->keys.tag, proto::TagAlgorithm::kChaCha20Poly1305);
  EXPECT_EQ(est->ack.robot_name, "grasp-host");
  EXPECT_EQ(p.initiator->state(), Initiator::State::kEstablished);
  EXPECT_TRUE(p.responder->up());
}

TEST(HandshakeFsm, AnInitiatorThatDoesNotOfferPoly1305GetsHmac) {
  Pair p;
  p.icfg.capabilities = {"frames.jpeg", "tasks"};
  auto est = p.run();
  ASSERT_TRUE(est) << est.error().describe();
  EXPECT_EQ(est->keys.tag, proto::TagAlgorithm::kHmacSha256);
  EXPECT_FALSE(has_capability(est->ack.capabilities, kCapabilityTagPoly1305));
}

TEST(HandshakeFsm, AResponderThatDoesNotTakePoly1305GivesHmac) {
  Pair p;
  p.rcfg.take_poly1305 = false;
  auto est = p.run();
  ASSERT_TRUE(est) << est.error().describe();
  EXPECT_EQ(est->keys.tag, proto::TagAlgorithm::kHmacSha256);
}

TEST(HandshakeFsm, UnsignedLinksCompleteWithEmptyKeys) {
  Pair p;
  p.icfg.psk.clear();
  p.rcfg.psk.clear();
  auto est = p.run();
  ASSERT_TRUE(est) << est.error().describe();
  EXPECT_TRUE(est->keys.send.empty());
}

TEST(HandshakeFsm, WrongPskFailsTheHelloAuthentication) {
  Pair p;
  p.rcfg.psk = std::vector<std::uint8_t>(32, 0x43);
  p.start();
  auto refused = p.responder->on_hello(*p.send_hello(), "ffeeddccbbaa99887766554433221100");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kBadAuth);
  EXPECT_EQ(p.responder->state(), Responder::State::kFailed);
}

TEST(HandshakeFsm, WrongPskOnlyInTheSessionKeysFailsTheKeyConfirmation) {
  // A responder that derived its keys from another PSK (e.g. an unsigned handshake) cannot
  // authenticate the initiator's confirmation.
  Pair p;
  p.start();
  auto raw = p.send_hello();
  ASSERT_TRUE(raw);
  auto accepted = p.responder->on_hello(*raw, "ffeeddccbbaa99887766554433221100");
  ASSERT_TRUE(accepted);
  auto est = p.initiator->on_hello_ack(accepted->ack);
  ASSERT_TRUE(est);
  auto other = session_codec_keys(std::vector<std::uint8_t>(32, 0x43), p.initiator->nonce(), accepted->ack.nonce, true,
                                  HandshakeRole::kResponder);
  ASSERT_TRUE(other);
  End i{session_codecs(1, est->keys, kMaxPayload).value()};
  End r{session_codecs(0, *other, kMaxPayload).value()};
  auto confirm = deliver(i, r, Initiator::confirmation(1));
  ASSERT_FALSE(confirm);
  EXPECT_EQ(confirm.error().code, ErrorCode::kBadAuth);
}

TEST(HandshakeFsm, AReplayedHelloAckOfAnEarlierAttemptIsRefused) {
  Pair p;
  p.start();
  auto raw = p.send_hello("00112233445566778899aabbccddeeff");
  ASSERT_TRUE(raw);
  auto accepted = p.responder->on_hello(*raw, "ffeeddccbbaa99887766554433221100");
  ASSERT_TRUE(accepted);
  const proto::HelloAck recorded = accepted->ack;
  // The next attempt has a fresh nonce: the recorded answer does not echo it.
  p.initiator->begin(kT0_us + 1'000'000, "0123456789abcdef0123456789abcdef");
  auto est = p.initiator->on_hello_ack(recorded);
  ASSERT_FALSE(est);
  EXPECT_EQ(est.error().code, ErrorCode::kReplay);
  EXPECT_EQ(p.initiator->state(), Initiator::State::kFailed);
}

TEST(HandshakeFsm, ASecondHelloAckAfterEstablishmentIsRefused) {
  Pair p;
  p.start();
  auto raw = p.send_hello();
  auto accepted = p.responder->on_hello(*raw, "ffeeddccbbaa99887766554433221100");
  ASSERT_TRUE(accepted);
  ASSERT_TRUE(p.initiator->on_hello_ack(accepted->ack));
  auto again = p.initiator->on_hello_ack(accepted->ack);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kReplay);
}

TEST(HandshakeFsm, AnAckEchoingAnotherNonceIsRefusedAsReplay) {
  Pair p;
  p.start();
  p.initiator->begin(kT0_us, "00112233445566778899aabbccddeeff");
  proto::HelloAck ack;
  ack.role = proto::Role::kHost;
  ack.robot_name = "grasp-host";
  ack.nonce = "ffeeddccbbaa99887766554433221100";
  ack.peer_nonce = "00112233445566778899aabbccddeefe";
  auto est = p.initiator->on_hello_ack(ack);
  ASSERT_FALSE(est);
  EXPECT_EQ(est.error().code, ErrorCode::kReplay);
  EXPECT_NE(est.error().message.find("peer_nonce"), std::string::npos);
}

TEST(HandshakeFsm, AnErrorInsteadOfTheAckIsTheRespondersRefusalWithItsCode) {
  Pair p;
  p.start();
  p.initiator->begin(kT0_us, "00112233445566778899aabbccddeeff");
  auto est = p.initiator->on_message(proto::ErrorMsg{ErrorCode::kUnsupported, "server full"});
  ASSERT_FALSE(est);
  EXPECT_EQ(est.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(est.error().message.find("server full"), std::string::npos);
  p.initiator->begin(kT0_us, "00112233445566778899aabbccddeeff");
  EXPECT_FALSE(p.initiator->on_message(proto::HeartbeatMsg{1}));
}

TEST(HandshakeFsm, AnOperatorNeedsTheOperatorCapability) {
  Pair p;
  p.icfg.role = proto::Role::kHost;
  p.icfg.name = "pi-7";
  p.icfg.capabilities = {std::string(kCapabilityOperator)};
  p.start();
  auto raw = p.send_hello();
  ASSERT_TRUE(raw);
  auto accepted = p.responder->on_hello(*raw, "ffeeddccbbaa99887766554433221100");
  ASSERT_TRUE(accepted) << accepted.error().describe();
  EXPECT_TRUE(accepted->operator_connection);
  EXPECT_EQ(accepted->hello.robot_name, "pi-7");

  Pair q;
  q.icfg.role = proto::Role::kHost;
  q.icfg.capabilities = {"tasks"};
  q.start();
  auto raw2 = q.send_hello();
  ASSERT_TRUE(raw2);
  auto refused = q.responder->on_hello(*raw2, "ffeeddccbbaa99887766554433221100");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(refused.error().message.find("operator"), std::string::npos);
  EXPECT_EQ(q.responder->state(), Responder::State::kFailed);
}

TEST(HandshakeFsm, ARobotHelloIsNotAnOperatorConnection) {
  Pair p;
  p.start();
  auto accepted = p.responder->on_hello(*p.send_hello(), "ffeeddccbbaa99887766554433221100");
  ASSERT_TRUE(accepted);
  EXPECT_FALSE(accepted->operator_connection);
}

TEST(HandshakeFsm, TheResponderRefusesAnythingButAHelloFirst) {
  Pair p;
  p.start();
  const auto bytes = proto::encode_message(p.i_end->codecs.encoder, proto::HeartbeatMsg{1});
  auto refused = p.responder->on_hello(bytes, "ffeeddccbbaa99887766554433221100");
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("expected hello"), std::string::npos);
}

TEST(HandshakeFsm, OtherProtocolVersionsAreRefusedBothWays) {
  Pair p;
  p.start();
  proto::Hello hello = p.initiator->begin(kT0_us, "00112233445566778899aabbccddeeff");
  hello.protocol_version = proto::kProtocolVersion + 1;
  const auto bytes = proto::encode_message(p.i_end->codecs.encoder, hello);
  auto refused = p.responder->on_hello(bytes, "ffeeddccbbaa99887766554433221100");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kBadVersion);

  Pair q;
  q.start();
  auto accepted = q.responder->on_hello(*q.send_hello(), "ffeeddccbbaa99887766554433221100");
  ASSERT_TRUE(accepted);
  accepted->ack.protocol_version = proto::kProtocolVersion + 1;
  auto est = q.initiator->on_hello_ack(accepted->ack);
  ASSERT_FALSE(est);
  EXPECT_EQ(est.error().code, ErrorCode::kBadVersion);
}

TEST(HandshakeFsm, TheInitiatorsDeadlineRunsFromItsHello) {
  Pair p;
  p.start();
  p.initiator->begin(kT0_us, "00112233445566778899aabbccddeeff");
  EXPECT_EQ(p.initiator->deadline_us(), kT0_us + 500'000);
  EXPECT_FALSE(p.initiator->expired(kT0_us + 499'999));
  EXPECT_TRUE(p.initiator->expired(kT0_us + 500'000));
  p.initiator->fail();
  EXPECT_FALSE(p.initiator->expired(kT0_us + 600'000));  // only an attempt in progress expires
}

TEST(HandshakeFsm, TheRespondersDeadlineRunsFromTheAcceptAndStopsOnceUp) {
  Pair p;
  ASSERT_TRUE(p.run());
  EXPECT_FALSE(p.responder->expired(kT0_us + 10'000'000));
  Responder r(p.rcfg, kT0_us);
  EXPECT_FALSE(r.expired(kT0_us + 800'000));
  EXPECT_TRUE(r.expired(kT0_us + 800'001));
  EXPECT_FALSE(r.on_confirmed());  // no Hello yet: nothing to confirm
}

}  // namespace
}  // namespace grasp::session
