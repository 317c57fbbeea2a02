// Per-robot keys and the operator key (keys.hpp) through the real handshake state machines and
// codecs, the HKDF primitive's RFC 5869 known answers, and admission control (admission.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grasp/session/admission.hpp"
#include "grasp/session/codecs.hpp"
#include "grasp/session/initiator.hpp"
#include "grasp/session/keys.hpp"
#include "grasp/session/responder.hpp"

namespace grasp::session {
namespace {

constexpr std::int64_t kT0_us = 1'000'000;
const Psk kMaster(32, 0x5a);

std::vector<std::uint8_t> unhex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) out.push_back(std::stoi(hex.substr(i, 2), nullptr, 16));
  return out;
}

std::string hex(const std::vector<std::uint8_t>& v) {
  std::string s = key_hex(v);
  s.pop_back();
  return s;
}

TEST(Hkdf, MatchesRfc5869TestCase1) {
  const auto okm = hkdf_sha256(std::vector<std::uint8_t>(22, 0x0b), unhex("000102030405060708090a0b0c"),
                               unhex("f0f1f2f3f4f5f6f7f8f9"), 42);
  ASSERT_TRUE(okm);
  EXPECT_EQ(hex(*okm), "3cb25f25faacd57a90434f64d0362f2a2d2d0a90cf1a5a4c5db02d56ecc4c5bf34007208d5b887185865");
}

TEST(Hkdf, MatchesRfc5869TestCase3WithEmptySaltAndInfo) {
  const auto okm = hkdf_sha256(std::vector<std::uint8_t>(22, 0x0b), {}, {}, 42);
  ASSERT_TRUE(okm);
  EXPECT_EQ(hex(*okm), "8da4e775a563c18f715f802a063c5a31b8a11f5c5ee1879ec3454e5f3c738d2d9d201395faa4b61a96c8");
}

TEST(DerivedKeys, AreTheLabelledHkdfOfTheMasterAndDifferPerNameAndRole) {
  const auto a = derive_robot_key(kMaster, "pi-a").value();
  const std::string info = std::string(kRobotKeyLabel) + std::string(1, '\0') + "pi-a";
  EXPECT_EQ(a, hkdf_sha256(kMaster, {}, std::vector<std::uint8_t>(info.begin(), info.end()), 32).value());
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, derive_robot_key(kMaster, "pi-b").value());
  EXPECT_NE(a, derive_robot_key(Psk(32, 0x5b), "pi-a").value());
  EXPECT_NE(a, derive_operator_key(kMaster).value());
  // Pinned (computed independently with Python's hmac): deployed robots hold keys derived this way.
  EXPECT_EQ(hex(derive_robot_key(Psk(32, 0), "grasp-pi").value()),
            "34a104091a70258e68f4fa6950d14533c4495ef819eecfa7551763a35503d287");
  EXPECT_EQ(hex(derive_operator_key(Psk(32, 0)).value()),
            "0b36d064db2ba1c3e4f3fc8ed10aad45e4897429178f3c4f38b3f052c87a6721");
  EXPECT_FALSE(derive_robot_key(Psk(8, 1), "pi-a"));  // a short master is refused
}

TEST(KeyFileNames, OnlyASafeCharacterSetNamesAFile) {
  EXPECT_TRUE(is_key_file_name("grasp-pi_2.lab"));
  EXPECT_FALSE(is_key_file_name("../etc/passwd"));
  EXPECT_FALSE(is_key_file_name(".hidden"));
  EXPECT_FALSE(is_key_file_name("a/b"));
  EXPECT_FALSE(is_key_file_name(""));
}

// One handshake through the real codecs: the initiator holding `key`, the responder `ring`.
struct Run {
  Result<Established> established = make_error(ErrorCode::kInternal, "not run");
  Result<Accepted> accepted = make_error(ErrorCode::kInternal, "not run");
};

Run handshake(const Psk& key, const KeyRing& ring, const std::string& name, bool as_operator = false) {
  InitiatorConfig icfg;
  icfg.role = as_operator ? proto::Role::kHost : proto::Role::kFirmware;
  icfg.name = name;
  icfg.capabilities = {as_operator ? std::string(kCapabilityOperator) : std::string(kCapabilityTagPoly1305)};
  icfg.psk = key;
  ResponderConfig rcfg;
  rcfg.name = "grasp-host";
  rcfg.keys = ring;
  Initiator initiator(icfg);
  Responder responder(rcfg, kT0_us);
  auto i_codecs = handshake_codecs(1, key, 1 << 20).value();
  Run run;
  run.accepted = responder.on_hello(proto::encode_message(i_codecs.encoder, initiator.begin(kT0_us)));
  if (!run.accepted) {
    run.established = run.accepted.error();
    return run;
  }
  // The HelloAck, signed with the key the responder picked, reaches the initiator's decoder.
  auto r_codecs = handshake_codecs(0, run.accepted->key, 1 << 20).value();
  i_codecs.decoder.feed(proto::encode_message(r_codecs.encoder, run.accepted->ack));
  auto raw = i_codecs.decoder.next();
  if (!raw || !raw->ok()) {
    run.established = raw ? raw->error() : Error{ErrorCode::kInternal, "nothing decoded"};
    return run;
  }
  auto ack = proto::parse_message(raw->value());
  run.established = initiator.on_message(*ack);
  if (!run.established) return run;
  // Key confirmation: the responder authenticates the initiator's first session frame.
  auto i_session = session_codecs(1, run.established->keys, 1 << 20).value();
  auto r_session = session_codecs(0, run.accepted->keys, 1 << 20).value();
  r_session.decoder.feed(proto::encode_message(i_session.encoder, Initiator::confirmation(1)));
  auto confirm = r_session.decoder.next();
  if (!confirm || !confirm->ok()) run.established = confirm ? confirm->error() : Error{ErrorCode::kInternal, "none"};
  return run;
}

TEST(PerRobotKeys, ARobotHoldingItsDerivedKeyCompletesTheHandshake) {
  const auto ring = KeyRing::from_master(kMaster);
  auto r = handshake(derive_robot_key(kMaster, "pi-a").value(), ring, "pi-a");
  ASSERT_TRUE(r.established) << r.established.error().describe();
  EXPECT_EQ(r.accepted->key, derive_robot_key(kMaster, "pi-a").value());
  EXPECT_EQ(r.established->keys.tag, proto::TagAlgorithm::kChaCha20Poly1305);
}

TEST(PerRobotKeys, TheKeyOfRobotACannotClaimTheNameOfRobotB) {
  const auto ring = KeyRing::from_master(kMaster);
  auto r = handshake(derive_robot_key(kMaster, "pi-a").value(), ring, "pi-b");
  ASSERT_FALSE(r.accepted);
  EXPECT_EQ(r.accepted.error().code, ErrorCode::kBadAuth);
  EXPECT_NE(r.accepted.error().message.find("the key of robot 'pi-b'"), std::string::npos);
}

TEST(PerRobotKeys, ARobotKeyCannotOpenAnOperatorSessionButTheOperatorKeyCan) {
  const auto ring = KeyRing::from_master(kMaster);
  auto robot = handshake(derive_robot_key(kMaster, "pi-a").value(), ring, "pi-a", /*as_operator=*/true);
  ASSERT_FALSE(robot.accepted);
  EXPECT_EQ(robot.accepted.error().code, ErrorCode::kBadAuth);
  EXPECT_NE(robot.accepted.error().message.find("operator key"), std::string::npos);
  auto op = handshake(derive_operator_key(kMaster).value(), ring, "pi-a", /*as_operator=*/true);
  ASSERT_TRUE(op.established) << op.established.error().describe();
  EXPECT_TRUE(op.accepted->operator_connection);
}

TEST(PerRobotKeys, AHostWithoutTheRobotsKeyCannotPoseAsItsHost) {
  // Robot B's key (all another robot holds) answering robot A: A's decoder rejects the HelloAck.
  const Psk key_a = derive_robot_key(kMaster, "pi-a").value();
  const Psk key_b = derive_robot_key(kMaster, "pi-b").value();
  auto r = handshake(key_a, KeyRing::shared(key_b), "pi-a");
  ASSERT_FALSE(r.accepted);  // and A's own Hello fails under B's key
  // Even a responder that skips the Hello check (answers with B's key) cannot be accepted by A.
  InitiatorConfig icfg;
  icfg.name = "pi-a";
  icfg.psk = key_a;
  Initiator initiator(icfg);
  auto i_codecs = handshake_codecs(1, key_a, 1 << 20).value();
  const proto::Hello hello = initiator.begin(kT0_us);
  proto::HelloAck ack;
  ack.role = proto::Role::kHost;
  ack.robot_name = "impostor";
  ack.nonce = proto::make_nonce();
  ack.peer_nonce = hello.nonce;
  auto b_codecs = handshake_codecs(0, key_b, 1 << 20).value();
  i_codecs.decoder.feed(proto::encode_message(b_codecs.encoder, ack));
  auto raw = i_codecs.decoder.next();
  ASSERT_TRUE(raw);
  ASSERT_FALSE(raw->ok());
  EXPECT_EQ(raw->error().code, ErrorCode::kBadAuth);
}

TEST(PerRobotKeys, AnUnsignedHelloIsRefusedWhenTheNamedRobotHasAKey) {
  auto r = handshake(Psk{}, KeyRing::from_master(kMaster), "pi-a");
  ASSERT_FALSE(r.accepted);
  EXPECT_EQ(r.accepted.error().code, ErrorCode::kBadAuth);
}

TEST(PerRobotKeys, TheSharedKeyStillWorksForEveryRoleInCompatibilityMode) {
  const Psk shared(32, 0x11);
  EXPECT_TRUE(handshake(shared, KeyRing::shared(shared), "pi-a").established);
  EXPECT_TRUE(handshake(shared, KeyRing::shared(shared), "pi-z", true).established);
}

struct KeyDir {
  KeyDir() {
    path = std::filesystem::temp_directory_path() / ("grasp-keys-" + proto::make_nonce());
    std::filesystem::create_directories(path);
  }
  ~KeyDir() { std::filesystem::remove_all(path); }
  void put(const std::string& name, const Psk& key) const { std::ofstream(path / (name + ".key")) << key_hex(key); }
  std::filesystem::path path;
};

TEST(KeyDirectory, EachRobotHoldsTheKeyInItsFileAndAMissingFileIsRefused) {
  KeyDir dir;
  const Psk key_a(32, 0xa1), key_b(32, 0xb2), op(32, 0x0f);
  dir.put("pi-a", key_a);
  dir.put("pi-b", key_b);
  const auto ring = KeyRing::from_directory(dir.path.string(), op);
  EXPECT_TRUE(handshake(key_a, ring, "pi-a").established);
  EXPECT_FALSE(handshake(key_a, ring, "pi-b").accepted);
  auto missing = handshake(key_a, ring, "pi-c");
  ASSERT_FALSE(missing.accepted);
  EXPECT_EQ(missing.accepted.error().code, ErrorCode::kBadAuth);
  EXPECT_TRUE(handshake(op, ring, "pi-a", true).established);
  EXPECT_FALSE(handshake(key_a, ring, "pi-a", true).accepted);
  // Rotation: a new file takes effect at the next handshake.
  dir.put("pi-a", Psk(32, 0xa2));
  EXPECT_FALSE(handshake(key_a, ring, "pi-a").accepted);
  EXPECT_TRUE(handshake(Psk(32, 0xa2), ring, "pi-a").established);
}

TEST(KeyDirectory, WithoutAnOperatorKeyNoOperatorSessionOpens) {
  KeyDir dir;
  auto r = handshake(Psk(32, 1), KeyRing::from_directory(dir.path.string(), {}), "pi-a", true);
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.accepted.error().message.find("no operator key"), std::string::npos);
}

// ---- admission -------------------------------------------------------------------------

TEST(Admission, AFloodFromOneAddressEvictsOnlyItsOwnOldestPendingConnection) {
  Admission a({32, 4});
  ASSERT_TRUE(a.on_connect(1'000'000, "10.0.0.9").admit);  // a robot
  for (std::uint64_t id = 1; id <= 4; ++id) EXPECT_TRUE(a.on_connect(id, "10.0.0.66").evict.empty());
  for (std::uint64_t id = 5; id <= 1000; ++id) {
    const auto d = a.on_connect(id, "10.0.0.66");
    ASSERT_TRUE(d.admit);
    ASSERT_EQ(d.evict, std::vector<std::uint64_t>{id - 4});
  }
  EXPECT_EQ(a.pending_from("10.0.0.66"), 4u);
  EXPECT_EQ(a.pending_from("10.0.0.9"), 1u);  // never touched
}

TEST(Admission, AtTheTotalCapTheBusiestAddressLosesItsOldestAndVerifiedHellosAreNeverEvicted) {
  Admission a({4, 4});
  a.on_connect(1, "robot");
  a.on_verified(1);
  a.on_connect(2, "x");
  a.on_connect(3, "y");
  a.on_connect(4, "y");
  auto d = a.on_connect(5, "z");
  ASSERT_TRUE(d.admit);
  EXPECT_EQ(d.evict, std::vector<std::uint64_t>{3});  // y holds the most unverified
  a.on_verified(2);
  a.on_verified(4);
  a.on_verified(5);
  d = a.on_connect(6, "w");  // every pending connection holds a verified Hello: the newest is refused
  EXPECT_FALSE(d.admit);
  EXPECT_TRUE(d.evict.empty());
  a.on_done(1);
  EXPECT_TRUE(a.on_connect(6, "w").admit);
  EXPECT_EQ(a.pending(), 4u);
  EXPECT_EQ(a.unverified(), 1u);
}

TEST(Admission, ConfigValidationNamesTheKey) {
  EXPECT_FALSE(validate(AdmissionConfig{0, 1}));
  auto s = validate(AdmissionConfig{4, 8});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("link.max_pending_per_address"), std::string::npos);
  EXPECT_TRUE(validate(AdmissionConfig{}));
}

}  // namespace
}  // namespace grasp::session
