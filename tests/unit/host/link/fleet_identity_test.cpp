// The server's admission control (pending connections capped apart from sessions, evict-oldest),
// per-robot keys and the operator key over real sockets, and the namesake rule. The peers are
// scripted BlockingPeers and raw loopback sockets; every wait is bounded (wait_until).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <thread>
#include <vector>

#include "grasp/host_link/server.hpp"
#include "grasp/session/keys.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/fake_detector.hpp"
#include "grasp/testing/socket.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp::host_link {
namespace {

using grasp::testing::BlockingPeer;
using grasp::testing::FakeDetector;
using grasp::testing::wait_until;

const session::Psk kMaster(32, 0x77);
const session::Psk kShared(32, 0x33);
constexpr Box kBox{0.5, 0.5, 0.2, 0.2};

session::Psk robot_key(const std::string& name) { return session::derive_robot_key(kMaster, name).value(); }

struct Server_ {
  explicit Server_(ServerConfig cfg) {
    cfg.bind_address = "127.0.0.1";
    cfg.port = 0;
    server = Server::create(cfg, []() -> Result<std::unique_ptr<perception::Detector>> {
               return std::unique_ptr<perception::Detector>(std::make_unique<FakeDetector>(kBox, nullptr));
             }).value();
    EXPECT_TRUE(server->start().ok());
  }
  std::uint16_t port() const { return server->port(); }
  std::unique_ptr<Server> server;
};

ServerConfig keyed_config() {
  ServerConfig c;
  c.keys = session::KeyRing::from_master(kMaster);
  c.heartbeat = {50, 4};
  c.handshake_timeout_ms = 10'000;  // long: in these tests slots are freed by eviction, not by the deadline
  return c;
}

// A robot Hello sent by hand, and the server's answer as the robot's decoder reads it.
std::optional<proto::ErrorMsg> refusal_for(BlockingPeer& peer, const std::string& name) {
  proto::Hello hello;
  hello.role = proto::Role::kFirmware;
  hello.robot_name = name;
  hello.nonce = proto::make_nonce();
  if (!peer.send(hello)) return std::nullopt;
  auto raw = peer.recv();
  if (!raw || !raw->ok() || raw->value().header.type != proto::MessageType::kError) return std::nullopt;
  auto err = proto::parse_error(raw->value().payload);
  if (!err) return std::nullopt;
  return *err;
}

TEST(Admission, PendingConnectionsDoNotCountAgainstMaxSessions) {
  ServerConfig c = keyed_config();
  c.max_sessions = 1;
  Server_ s(c);
  std::vector<int> idle;
  for (int i = 0; i < 3; ++i) idle.push_back(testing::connect_loopback(s.port()));
  ASSERT_TRUE(wait_until([&] { return s.server->stats().pending_connections == 3; }));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(s.port(), robot_key("pi-1")) && robot.handshake("pi-1"));
  ASSERT_TRUE(wait_until([&] { return s.server->stats().sessions_up == 1; }));
  EXPECT_EQ(s.server->stats().authenticated_sessions, 1u);
  // The session cap applies to authenticated sessions: a second robot is refused by name.
  BlockingPeer other;
  ASSERT_TRUE(other.connect(s.port(), robot_key("pi-2")));
  auto err = refusal_for(other, "pi-2");
  ASSERT_TRUE(err);
  EXPECT_EQ(err->code, ErrorCode::kUnsupported);
  EXPECT_NE(err->message.find("link.max_sessions"), std::string::npos);
  for (int fd : idle) ::close(fd);
}

TEST(Admission, OverThePerAddressCapTheOldestPendingConnectionOfThatAddressIsClosed) {
  ServerConfig c = keyed_config();
  c.max_pending_per_address = 2;
  Server_ s(c);
  const int first = testing::connect_loopback(s.port());
  ASSERT_TRUE(wait_until([&] { return s.server->stats().pending_connections == 1; }));
  const int second = testing::connect_loopback(s.port());
  ASSERT_TRUE(wait_until([&] { return s.server->stats().pending_connections == 2; }));
  const int third = testing::connect_loopback(s.port());
  ASSERT_TRUE(wait_until([&] { return s.server->stats().pending_evicted == 1; }));
  std::uint8_t byte = 0;
  EXPECT_EQ(::read(first, &byte, 1), 0);  // closed by the server (EOF)
  EXPECT_EQ(s.server->stats().pending_connections, 2u);
  ::close(first);
  ::close(second);
  ::close(third);
}

TEST(Admission, AFloodOfIdleConnectionsDoesNotKeepARealRobotOut) {
  ServerConfig c = keyed_config();
  c.max_pending = 8;
  c.max_pending_per_address = 4;  // the robot and the flood share 127.0.0.1
  Server_ s(c);
  std::atomic<bool> stop{false};
  std::atomic<int> opened{0};
  std::thread flood([&] {
    std::vector<int> fds;
    while (!stop.load() && opened.load() < 20'000) {
      const int fd = testing::connect_loopback(s.port());
      if (fd >= 0) fds.push_back(fd);
      ++opened;
      if (fds.size() > 64) {  // keep our own descriptors bounded; the server has long evicted these
        ::close(fds.front());
        fds.erase(fds.begin());
      }
    }
    for (int fd : fds) ::close(fd);
  });
  ASSERT_TRUE(wait_until([&] { return s.server->stats().pending_evicted > 50; }));
  // A robot that retries like grasp-fw's client gets its session while the flood goes on.
  bool up = false;
  for (int attempt = 0; attempt < 20 && !up; ++attempt) {
    BlockingPeer robot;
    up = robot.connect(s.port(), robot_key("pi-1")) && robot.handshake("pi-1", false, 2000) &&
         wait_until([&] { return s.server->stats().sessions_up == 1; }, 2000);
  }
  const auto st = s.server->stats();
  stop = true;
  flood.join();
  EXPECT_TRUE(up);
  EXPECT_GT(st.pending_evicted, 50u);
  EXPECT_LE(st.pending_connections, 8u);
}

TEST(Identity, EachRobotHoldsItsOwnKeyAndCannotClaimAnotherName) {
  Server_ s(keyed_config());
  BlockingPeer a;
  ASSERT_TRUE(a.connect(s.port(), robot_key("pi-a")) && a.handshake("pi-a"));
  BlockingPeer impostor;
  ASSERT_TRUE(impostor.connect(s.port(), robot_key("pi-a")));
  EXPECT_FALSE(impostor.handshake("pi-b", false, 1000));
  ASSERT_TRUE(wait_until([&] { return s.server->stats().errors(ErrorCode::kBadAuth) == 1; }));
  BlockingPeer shared_key;  // the old shared key is no key here
  ASSERT_TRUE(shared_key.connect(s.port(), kShared));
  EXPECT_FALSE(shared_key.handshake("pi-c", false, 1000));
  EXPECT_EQ(s.server->stats().sessions_up, 1u);
}

TEST(Identity, ARobotKeyCannotOpenAnOperatorSessionAndTheOperatorKeyCan) {
  Server_ s(keyed_config());
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(s.port(), robot_key("pi-a")) && robot.handshake("pi-a"));
  BlockingPeer fake_op;
  ASSERT_TRUE(fake_op.connect(s.port(), robot_key("pi-a")));
  EXPECT_FALSE(fake_op.handshake("pi-a", /*as_operator=*/true, 1000));
  BlockingPeer op;
  ASSERT_TRUE(op.connect(s.port(), session::derive_operator_key(kMaster).value()) &&
              op.handshake("pi-a", /*as_operator=*/true));
  ASSERT_TRUE(wait_until([&] { return s.server->stats().sessions_up == 2; }));
}

TEST(Identity, ANamesakeIsRefusedByNameWhileTheFirstIsAliveAndTakesOverOnceItIsDeclaredDead) {
  Server_ s(keyed_config());
  BlockingPeer first;
  ASSERT_TRUE(first.connect(s.port(), robot_key("pi-1")) && first.handshake("pi-1"));
  ASSERT_TRUE(wait_until([&] { return s.server->stats().sessions_up == 1; }));
  // While the first answers heartbeats, every namesake is refused, and the first stays up.
  for (int i = 0; i < 3; ++i) {
    BlockingPeer namesake;
    ASSERT_TRUE(namesake.connect(s.port(), robot_key("pi-1")));
    auto err = refusal_for(namesake, "pi-1");
    ASSERT_TRUE(err);
    EXPECT_EQ(err->code, ErrorCode::kNameInUse);
    EXPECT_NE(err->message.find("robot name 'pi-1' is already connected from 127.0.0.1:"), std::string::npos)
        << err->message;
    EXPECT_TRUE(first.recv_type(proto::MessageType::kHeartbeat, 1000));  // answers it too
  }
  EXPECT_EQ(s.server->stats().names_in_use_refused, 3u);
  EXPECT_EQ(s.server->stats().sessions_closed, 3u);  // only the namesakes
  // The first goes silent; its watchdog (4 x 50 ms) declares it dead, and the name is free.
  ASSERT_TRUE(wait_until([&] { return s.server->stats().heartbeat_timeouts == 1; }));
  BlockingPeer second;
  ASSERT_TRUE(second.connect(s.port(), robot_key("pi-1")) && second.handshake("pi-1"));
  ASSERT_TRUE(wait_until([&] { return s.server->stats().sessions_up == 2; }));
}

TEST(Identity, ConfigWithBothASharedKeyAndPerRobotKeysIsRefused) {
  ServerConfig c = keyed_config();
  c.psk = kShared;
  auto v = validate(c);
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find("link.psk_hex"), std::string::npos);
}

}  // namespace
}  // namespace grasp::host_link
