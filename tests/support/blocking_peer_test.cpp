// The shared test peer against itself: an initiator and a responder BlockingPeer agree on the
// session keys and tag algorithm the handshake rules give, and refuse what those rules refuse.
#include "grasp/testing/blocking_peer.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <future>

#include "grasp/testing/socket.hpp"

namespace grasp::testing {
namespace {

const std::vector<std::uint8_t> kPsk(32, 0x42);

struct Pair {
  BlockingPeer responder{kPsk, Listen{}};
  BlockingPeer initiator;
  // Both handshakes at once (each blocks on the other's message); true when both succeed.
  bool handshake(const std::string& name = "arm", bool as_operator = false) {
    if (!responder.bound() || !initiator.connect(responder.port(), kPsk) || !responder.accept()) return false;
    auto answered = std::async(std::launch::async, [this] { return responder.respond_handshake(true, 2000); });
    const bool initiated = initiator.handshake(name, as_operator, 2000);
    return answered.get() && initiated;
  }
};

TEST(BlockingPeer, BothRolesAgreeOnHmacWhenTheResponderDeclinesPoly1305) {
  Pair p;
  p.initiator.offer_poly1305 = true;
  ASSERT_TRUE(p.handshake("arm-1"));
  EXPECT_EQ(p.responder.hello().robot_name, "arm-1");
  EXPECT_EQ(p.responder.hello().role, proto::Role::kFirmware);
  EXPECT_EQ(p.initiator.tag(), proto::TagAlgorithm::kHmacSha256);
  EXPECT_EQ(p.responder.tag(), proto::TagAlgorithm::kHmacSha256);
  EXPECT_EQ(p.initiator.session_key(), p.responder.session_key());
  EXPECT_NE(p.initiator.session_key(), kPsk);
}

TEST(BlockingPeer, BothRolesAgreeOnPoly1305WhenOfferedAndAccepted) {
  Pair p;
  p.initiator.offer_poly1305 = true;
  p.responder.accept_poly1305 = true;
  ASSERT_TRUE(p.handshake());
  EXPECT_EQ(p.initiator.tag(), proto::TagAlgorithm::kChaCha20Poly1305);
  EXPECT_EQ(p.responder.tag(), proto::TagAlgorithm::kChaCha20Poly1305);
  // Each direction's key pairs up: a message sent one way authenticates at the other end.
  ASSERT_TRUE(p.responder.send(proto::HeartbeatMsg{7}));
  auto hb = p.initiator.recv(2000);
  ASSERT_TRUE(hb && hb->ok());
  EXPECT_TRUE(hb->value().authenticated);
  ASSERT_TRUE(p.initiator.send(proto::HeartbeatMsg{8}));
  auto back = p.responder.recv(2000);
  ASSERT_TRUE(back && back->ok());
  EXPECT_TRUE(back->value().authenticated);
}

TEST(BlockingPeer, OperatorHelloCarriesRoleHostAndTheOperatorCapability) {
  Pair p;
  ASSERT_TRUE(p.handshake("arm-2", /*as_operator=*/true));
  EXPECT_EQ(p.responder.hello().role, proto::Role::kHost);
  EXPECT_EQ(p.responder.hello().robot_name, "arm-2");
  ASSERT_EQ(p.responder.hello().capabilities.size(), 1u);
  EXPECT_EQ(p.responder.hello().capabilities[0], "operator");
}

TEST(BlockingPeer, StaleNonceEchoFailsTheInitiatorsHandshake) {
  Pair p;
  ASSERT_TRUE(p.initiator.connect(p.responder.port(), kPsk) && p.responder.accept());
  auto answered = std::async(std::launch::async, [&] { return p.responder.respond_handshake(false, 500); });
  EXPECT_FALSE(p.initiator.handshake("arm", false, 2000));
  EXPECT_FALSE(answered.get());  // no confirming heartbeat comes
}

TEST(BlockingPeer, RecvTimesOutWhenNothingComesAndSeesTheClose) {
  Pair p;
  ASSERT_TRUE(p.handshake());
  EXPECT_FALSE(p.initiator.recv(50));
  EXPECT_FALSE(p.initiator.eof());
  p.responder.close();
  EXPECT_TRUE(p.initiator.wait_closed(2000));
  EXPECT_TRUE(p.initiator.eof());
}

TEST(BlockingPeer, RecordsEveryByteItSends) {
  Pair p;
  ASSERT_TRUE(p.handshake());
  const auto before = p.initiator.sent().size();
  const auto frame = p.initiator.encode(proto::HeartbeatMsg{1});
  ASSERT_TRUE(p.initiator.send_bytes(frame));
  EXPECT_EQ(p.initiator.sent().size(), before + frame.size());
}

TEST(LoopbackSockets, APairCarriesBytesBothWays) {
  const auto [a, b] = loopback_pair();
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  const std::uint8_t out[3] = {1, 2, 3};
  std::uint8_t in[3] = {};
  ASSERT_TRUE(write_all(a, out, 3));
  ASSERT_TRUE(read_exact(b, in, 3));
  EXPECT_EQ(in[2], 3);
  ::close(a);
  EXPECT_FALSE(read_exact(b, in, 1));  // the peer closed
  ::close(b);
}

}  // namespace
}  // namespace grasp::testing
