#include "grasp/session/handshake.hpp"

#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <string>

#include <gtest/gtest.h>

namespace grasp::session {
namespace {

const std::vector<std::uint8_t> kPsk(32, 0x42);

TEST(Handshake, SessionKeyDependsOnBothNoncesAndTheKey) {
  auto k1 = derive_session_key(kPsk, "aaaa", "bbbb");
  auto k2 = derive_session_key(kPsk, "aaaa", "bbbc");
  auto k3 = derive_session_key(kPsk, "aaab", "bbbb");
  auto k4 = derive_session_key(std::vector<std::uint8_t>(32, 0x43), "aaaa", "bbbb");
  ASSERT_TRUE(k1 && k2 && k3 && k4);
  EXPECT_EQ(k1->size(), kSessionKeySize);
  EXPECT_NE(*k1, *k2);
  EXPECT_NE(*k1, *k3);
  EXPECT_NE(*k1, *k4);
  EXPECT_EQ(*k1, *derive_session_key(kPsk, "aaaa", "bbbb"));  // both ends derive the same key
}

TEST(Handshake, NonceBoundaryIsUnambiguous) {
  // "ab"+"c" and "a"+"bc" must not collide (the separator byte).
  EXPECT_NE(*derive_session_key(kPsk, "ab", "c"), *derive_session_key(kPsk, "a", "bc"));
}

TEST(Handshake, EmptyPskGivesAnUnsignedLinkAndEmptyNonceIsRefused) {
  auto k = derive_session_key({}, "aa", "bb");
  ASSERT_TRUE(k);
  EXPECT_TRUE(k->empty());
  EXPECT_FALSE(derive_session_key(kPsk, "", "bb").ok());
}

std::vector<std::uint8_t> hmac_sha256(const std::vector<std::uint8_t>& key, const std::string& msg) {
  std::vector<std::uint8_t> out(32);
  unsigned int len = 0;
  EXPECT_NE(HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
                 reinterpret_cast<const unsigned char*>(msg.data()), msg.size(), out.data(), &len),
            nullptr);
  EXPECT_EQ(len, 32u);
  return out;
}

// Known answers from OpenSSL's HMAC directly: deployed peers derive these bytes, so a change
// here would break every mixed-version link (the keys are never sent, so only this catches it).
TEST(Handshake, KeyDerivationIsTheDocumentedHmacOfLabelAndNonces) {
  const auto k = hmac_sha256(kPsk, std::string("grasp-link-session-v1\0aaaa\0bbbb", 31));
  EXPECT_EQ(*derive_session_key(kPsk, "aaaa", "bbbb"), k);
  auto robot = session_codec_keys(kPsk, "aaaa", "bbbb", true, HandshakeRole::kInitiator);
  ASSERT_TRUE(robot);
  EXPECT_EQ(robot->send, hmac_sha256(k, std::string("grasp-link-direction-v1\0initiator", 33)));
  EXPECT_EQ(robot->receive, hmac_sha256(k, std::string("grasp-link-direction-v1\0responder", 33)));
}

TEST(Handshake, HmacSessionsUseTheSessionKeyBothWays) {
  auto k = derive_session_key(kPsk, "aaaa", "bbbb");
  auto keys = session_codec_keys(kPsk, "aaaa", "bbbb", /*poly1305=*/false, HandshakeRole::kInitiator);
  ASSERT_TRUE(k && keys);
  EXPECT_EQ(keys->tag, proto::TagAlgorithm::kHmacSha256);
  EXPECT_EQ(keys->send, *k);
  EXPECT_EQ(keys->receive, *k);
}

TEST(Handshake, Poly1305SessionsHaveOneKeyPerDirectionThatPairUpAcrossTheTwoSides) {
  auto k = derive_session_key(kPsk, "aaaa", "bbbb");
  auto robot = session_codec_keys(kPsk, "aaaa", "bbbb", true, HandshakeRole::kInitiator);
  auto host = session_codec_keys(kPsk, "aaaa", "bbbb", true, HandshakeRole::kResponder);
  ASSERT_TRUE(k && robot && host);
  EXPECT_EQ(robot->tag, proto::TagAlgorithm::kChaCha20Poly1305);
  EXPECT_EQ(host->tag, proto::TagAlgorithm::kChaCha20Poly1305);
  EXPECT_EQ(robot->send.size(), proto::kPoly1305KeySize);
  EXPECT_EQ(robot->send, host->receive);
  EXPECT_EQ(robot->receive, host->send);
  EXPECT_NE(robot->send, robot->receive);  // a frame cannot be reflected to its sender
  EXPECT_NE(robot->send, *k);
  EXPECT_NE(robot->receive, *k);
  // A new handshake (other nonces) gives other keys.
  auto again = session_codec_keys(kPsk, "aaaa", "bbbc", true, HandshakeRole::kInitiator);
  ASSERT_TRUE(again);
  EXPECT_NE(again->send, robot->send);
  // The keys work with the codec, end to end, in both directions.
  auto enc = proto::Encoder::create({1, robot->send, 0, {}, robot->tag});
  auto dec = proto::Decoder::create({proto::kDefaultMaxPayload, host->receive, nullptr, host->tag});
  ASSERT_TRUE(enc && dec);
  dec->feed(enc->encode(proto::MessageType::kHeartbeat, std::vector<std::uint8_t>{'{', '}'}));
  auto got = dec->next();
  ASSERT_TRUE(got && got->ok());
  EXPECT_TRUE(got->value().authenticated);
}

TEST(Handshake, UnsignedLinksGetEmptyKeysWhateverWasOffered) {
  auto keys = session_codec_keys({}, "aa", "bb", true, HandshakeRole::kResponder);
  ASSERT_TRUE(keys);
  EXPECT_TRUE(keys->send.empty());
  EXPECT_TRUE(keys->receive.empty());
  EXPECT_FALSE(session_codec_keys(kPsk, "", "bb", true, HandshakeRole::kInitiator).ok());
}

TEST(Handshake, AckMustEchoOurNonce) {
  proto::HelloAck ack;
  ack.role = proto::Role::kHost;
  ack.nonce = "00112233445566778899aabbccddeeff";
  ack.peer_nonce = "ffeeddccbbaa99887766554433221100";
  auto s = check_hello_ack(ack, "0123456789abcdef0123456789abcdef");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kReplay);
  ack.peer_nonce = "0123456789abcdef0123456789abcdef";
  EXPECT_TRUE(check_hello_ack(ack, "0123456789abcdef0123456789abcdef").ok());
  ack.role = proto::Role::kFirmware;
  EXPECT_FALSE(check_hello_ack(ack, "0123456789abcdef0123456789abcdef").ok());
}

TEST(Handshake, HelloWithOtherProtocolVersionIsRefusedByName) {
  proto::Hello h;
  h.robot_name = "pi";
  h.nonce = "0123456789abcdef";
  EXPECT_TRUE(check_hello(h).ok());
  h.protocol_version = proto::kProtocolVersion + 1;
  auto s = check_hello(h);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kBadVersion);
  EXPECT_NE(s.error().message.find("protocol_version"), std::string::npos);
}

TEST(Handshake, CapabilityLookup) {
  EXPECT_TRUE(has_capability({"tasks", "operator"}, kCapabilityOperator));
  EXPECT_FALSE(has_capability({"tasks"}, kCapabilityOperator));
}

}  // namespace
}  // namespace grasp::session
