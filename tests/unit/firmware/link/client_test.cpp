#include "grasp/link/client.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>

#include <chrono>
#include <nlohmann/json.hpp>

#include "grasp/link/client_config.hpp"
#include "grasp/session/handshake.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/test_task.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp::link {
namespace {

using grasp::testing::BlockingPeer;
using grasp::testing::Listen;
using grasp::testing::wait_until;

const std::vector<std::uint8_t> kPsk(32, 0x5a);
const std::vector<std::uint8_t> kJpeg = {0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3, 4, 0xFF, 0xD9};

ClientConfig test_config(std::uint16_t port, std::vector<std::uint8_t> psk = kPsk, std::int64_t heartbeat_ms = 50) {
  ClientConfig c;
  c.port = port;
  c.robot_name = "pi-test";
  c.psk = std::move(psk);
  c.heartbeat = {heartbeat_ms, 3};  // 50 ms period: loss after 150 ms keeps the tests short
  c.backoff = {5, 20, 2.0, 0.0};
  c.connect_timeout_ms = 1000;
  c.handshake_timeout_ms = 300;
  return c;
}

TEST(LinkClient, ConfigValidationNamesTheKey) {
  auto c = test_config(0);
  auto r = Client::create(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("link.port"), std::string::npos);
  c = test_config(1000, {});
  r = Client::create(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("link.psk_hex"), std::string::npos);
  c = test_config(1000, std::vector<std::uint8_t>(8, 1));
  EXPECT_FALSE(Client::create(c).ok());
}

TEST(LinkClient, HandshakeBringsLinkUpAndTaskReachesTheMailbox) {
  BlockingPeer host(kPsk, Listen{});
  ASSERT_TRUE(host.bound());
  auto client = Client::create(test_config(host.port())).value();
  EXPECT_FALSE(client->status().up);
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  EXPECT_EQ(host.hello().robot_name, "pi-test");
  EXPECT_EQ(host.hello().role, proto::Role::kFirmware);
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  // The client offered F16 tags; this host (like one that predates them) did not take the
  // offer, so the session stays on HMAC-SHA256, which the peer's codec checks frame by frame.
  EXPECT_TRUE(session::has_capability(host.hello().capabilities, session::kCapabilityTagPoly1305));
  EXPECT_EQ(client->status().tag, proto::TagAlgorithm::kHmacSha256);

  const proto::TaskMsg task = grasp::testing::red_objects_top_shelf_task(7);
  ASSERT_TRUE(host.send(task));
  ASSERT_TRUE(wait_until([&] { return client->tasks().refresh(); }));
  EXPECT_EQ(client->tasks().latest().generation, 1u);
  EXPECT_EQ(client->tasks().latest().task.task_id, 7u);
  EXPECT_EQ(client->tasks().latest().task.goal.instruction, task.goal.instruction);
  EXPECT_EQ(client->stats().sessions, 1u);
}

TEST(LinkClient, DetectionsCarryTheCaptureTimeOfTheFrameTheyAnswer) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port())).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));

  ASSERT_TRUE(client->submit_frame(CameraId::kEffector, 123'456, 640, 480, kJpeg));
  auto raw = host.recv_type(proto::MessageType::kFrame);
  ASSERT_TRUE(raw);
  auto frame = proto::parse_frame(raw->payload);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->capture_time_us, 123'456u);
  EXPECT_EQ(frame->width, 640);
  EXPECT_EQ(frame->jpeg, kJpeg);

  proto::DetectionsMsg det;
  det.frame_sequence = raw->header.sequence;
  det.camera = CameraId::kEffector;
  det.detections.push_back({"blue objects", {0.4, 0.6, 0.1, 0.2}, 0.9});
  ASSERT_TRUE(host.send(det));
  auto& box = client->detections(CameraId::kEffector);
  ASSERT_TRUE(wait_until([&] { return box.refresh(); }));
  EXPECT_EQ(box.latest().capture_us, 123'456);
  ASSERT_EQ(box.latest().msg.detections.size(), 1u);
  EXPECT_EQ(box.latest().msg.detections[0].label, "blue objects");

  // An answer to a frame this connection never sent has no known age: capture_us = -1 (stale).
  det.frame_sequence = raw->header.sequence + 1000;
  ASSERT_TRUE(host.send(det));
  ASSERT_TRUE(wait_until([&] { return box.refresh(); }));
  EXPECT_EQ(box.latest().capture_us, -1);
}

TEST(LinkClient, FramesAreRefusedWhileTheLinkIsDown) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port())).value();
  EXPECT_FALSE(client->submit_frame(CameraId::kShelf, 1, 640, 480, kJpeg));
  EXPECT_EQ(client->stats().frames_submitted, 0u);
}

TEST(LinkClient, NewestFrameWinsWhileTheSocketIsBusy) {
  BlockingPeer host(kPsk, Listen{});
  // A long heartbeat period: this host does not answer heartbeats while the test floods it.
  auto client = Client::create(test_config(host.port(), kPsk, 5'000)).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  // 2 MB frames into a host that does not read: the socket buffers fill, the link thread stays
  // busy writing, and every later submit overwrites the unsent one. The producer never blocks.
  std::vector<std::uint8_t> big(2 << 20, 0x11);
  big[0] = 0xFF;
  big[1] = 0xD8;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) client->submit_frame(CameraId::kEffector, i, 640, 480, big);
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  EXPECT_LT(std::chrono::duration_cast<std::chrono::seconds>(elapsed).count(), 5);
  // Now drain: the last frame sent must be the newest one submitted.
  std::int64_t last_capture = -1;
  while (auto raw = host.recv_type(proto::MessageType::kFrame, 1000)) {
    last_capture = static_cast<std::int64_t>(proto::parse_frame(raw->payload)->capture_time_us);
    if (last_capture == 49) break;
  }
  EXPECT_EQ(last_capture, 49);
  const auto s = client->stats();
  EXPECT_EQ(s.frames_submitted, 50u);
  EXPECT_GT(s.frames_dropped, 0u);
  EXPECT_EQ(s.frames_sent + s.frames_dropped, 50u);
}

// The producer writes a frame itself when the link thread is idle, and otherwise leaves it in
// its camera's slot. Mixed, the two paths must never let a newer frame overtake an older one of
// the same camera (the host would answer a stale frame last), and every frame is either sent or
// counted as dropped.
TEST(LinkClient, DirectAndQueuedFramesKeepTheirOrderPerCamera) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port(), kPsk, 5'000)).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  // 256 KB frames: larger than a loopback socket takes at once, so some direct writes end
  // partial and the frames behind them go through the slots.
  std::vector<std::uint8_t> jpeg(256 << 10, 0x22);
  jpeg[0] = 0xFF;
  jpeg[1] = 0xD8;
  constexpr int kFrames = 60;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(client->submit_frame(i % 2 ? CameraId::kShelf : CameraId::kEffector, 1000 + i, 640, 480, jpeg));
  }
  std::array<std::int64_t, 2> last{-1, -1};
  std::uint32_t last_seq = 0;
  int received = 0;
  while (last[0] != 1000 + kFrames - 2 || last[1] != 1000 + kFrames - 1) {
    auto raw = host.recv_type(proto::MessageType::kFrame, 2000);
    ASSERT_TRUE(raw) << "frames stopped after " << received << " (last " << last[0] << ", " << last[1] << ")";
    auto f = proto::parse_frame(raw->payload);
    ASSERT_TRUE(f);
    const auto cam = static_cast<std::size_t>(f->camera == CameraId::kShelf ? 1 : 0);
    EXPECT_GT(static_cast<std::int64_t>(f->capture_time_us), last[cam]) << "an older frame was sent after a newer one";
    EXPECT_GT(raw->header.sequence, last_seq);
    last[cam] = static_cast<std::int64_t>(f->capture_time_us);
    last_seq = raw->header.sequence;
    ++received;
  }
  ASSERT_TRUE(wait_until([&] {
    const auto s = client->stats();
    return s.frames_sent + s.frames_dropped == static_cast<std::uint64_t>(kFrames);
  }));
  EXPECT_EQ(client->stats().frames_sent, static_cast<std::uint64_t>(received));
}

TEST(LinkClient, SilentHostIsDeclaredLostAndTheClientReconnects) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port())).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  const std::int64_t last_rx = client->status().last_rx_us;
  // The fake host sends nothing: after 3 x 50 ms the link must go down...
  ASSERT_TRUE(wait_until([&] { return !client->status().up; }));
  EXPECT_GE(client->stats().heartbeat_timeouts, 1u);
  EXPECT_EQ(client->status().last_rx_us, last_rx);
  // ...and come back by itself.
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  EXPECT_EQ(client->status().sessions, 2u);
}

TEST(LinkClient, ALinkThreadThatThrowsTakesTheLinkDownAndComesBackUp) {
  BlockingPeer host(kPsk, Listen{});
  std::atomic<int> ups{0};
  std::atomic<int> downs{0};
  ClientHooks hooks;
  hooks.on_link_change = [&](bool up) { (up ? ups : downs).fetch_add(1); };
  auto cfg = test_config(host.port());
  cfg.thread_restart_delay_ms = 5;
  auto client = Client::create(cfg, hooks).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  client->inject_thread_fault_for_test("injected fault");
  // The daemon is told the link is down (its loop holds)...
  ASSERT_TRUE(wait_until([&] { return downs.load() == 1; }));
  EXPECT_FALSE(client->status().up);
  // ...and the thread runs again and reconnects by itself.
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  EXPECT_EQ(ups.load(), 2);
  EXPECT_EQ(client->status().sessions, 2u);
  EXPECT_EQ(client->stats().thread_restarts, 1u);
  EXPECT_FALSE(client->status().failed);
}

TEST(LinkClient, ALinkThreadThatKeepsThrowingGivesUpAfterTheLimit) {
  BlockingPeer host(kPsk, Listen{});
  auto cfg = test_config(host.port());
  cfg.max_thread_restarts = 2;
  cfg.thread_restart_delay_ms = 1;
  auto client = Client::create(cfg).value();
  client->start();
  // No session in between: the third exception in a row is one too many.
  for (int i = 0; i < 3; ++i) client->inject_thread_fault_for_test("injected fault");
  ASSERT_TRUE(wait_until([&] { return client->status().failed; }));
  EXPECT_EQ(client->stats().thread_restarts, 2u);
  EXPECT_FALSE(client->status().up);
  client->stop();  // prompt: the thread has already ended
}

TEST(LinkClient, HeartbeatsKeepTheLinkUp) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port(), kPsk, 100)).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(wait_until([&] { return client->status().up; }));
  // Answer 10 of the client's heartbeats (at its 100 ms rate, 1 s: far beyond the 300 ms limit).
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(host.recv_type(proto::MessageType::kHeartbeat, 1000));
    ASSERT_TRUE(host.send(proto::HeartbeatMsg{static_cast<std::uint64_t>(i)}));
  }
  EXPECT_TRUE(client->status().up);
  EXPECT_EQ(client->stats().heartbeat_timeouts, 0u);
  EXPECT_GE(client->stats().heartbeats_received, 9u);
}

TEST(LinkClient, TelemetryIsPendingUntilItGoesOutWithAHeartbeat) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port(), kPsk, 100)).value();
  EXPECT_FALSE(client->telemetry_pending());
  proto::TelemetryMsg tm;
  tm.fsm_state = "DONE";
  client->submit_telemetry(tm);  // link down: it waits
  EXPECT_TRUE(client->telemetry_pending());
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.respond_handshake());
  ASSERT_TRUE(host.recv_type(proto::MessageType::kTelemetry, 2000));
  EXPECT_FALSE(client->telemetry_pending());
}

TEST(LinkClient, WrongKeyNeverBringsTheLinkUp) {
  BlockingPeer host(std::vector<std::uint8_t>(32, 0x77), Listen{});  // the host has another key
  auto client = Client::create(test_config(host.port())).value();
  client->start();
  ASSERT_TRUE(host.accept());
  auto r = host.recv();  // the client's Hello fails authentication at the host
  ASSERT_TRUE(r);
  ASSERT_FALSE(r->ok());
  EXPECT_EQ(r->error().code, ErrorCode::kBadAuth);
  // A HelloAck signed with the wrong key fails at the client: it gives up on the connection.
  proto::HelloAck ack;
  ack.nonce = proto::make_nonce();
  ack.peer_nonce = "00";
  host.send(ack);
  ASSERT_TRUE(wait_until([&] { return client->stats().handshake_failures >= 1; }));
  EXPECT_FALSE(client->status().up);
  EXPECT_EQ(client->stats().sessions, 0u);
}

TEST(LinkClient, ReplayedHelloAckIsRejected) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port())).value();
  client->start();
  ASSERT_TRUE(host.accept());
  EXPECT_FALSE(host.respond_handshake(/*echo_nonce=*/false, 500));
  ASSERT_TRUE(wait_until([&] { return client->stats().handshake_failures >= 1; }));
  EXPECT_EQ(client->stats().sessions, 0u);
  EXPECT_FALSE(client->status().up);
}

TEST(LinkClient, SilentPeerDuringHandshakeTimesOut) {
  BlockingPeer host(kPsk, Listen{});
  auto client = Client::create(test_config(host.port())).value();
  client->start();
  ASSERT_TRUE(host.accept());
  ASSERT_TRUE(host.recv_type(proto::MessageType::kHello));
  ASSERT_TRUE(wait_until([&] { return client->stats().handshake_failures >= 1; }));
  EXPECT_TRUE(host.accept());  // and it tries again
}

TEST(LinkClient, StopIsPromptEvenWhileConnecting) {
  // Nobody listens on this port: the client keeps backing off; stop() must still return.
  std::uint16_t port = 0;
  {
    BlockingPeer probe(kPsk, Listen{});
    port = probe.port();
  }
  auto client = Client::create(test_config(port)).value();
  client->start();
  ASSERT_TRUE(wait_until([&] { return client->stats().connect_failures >= 2; }));
  client->stop();
  EXPECT_FALSE(client->status().up);
}

}  // namespace
}  // namespace grasp::link

namespace grasp::link {
namespace {

// The host refuses the name each time, once in the handshake (the Error instead of the HelloAck)
// and once right after the session came up: either way the next attempt waits longer, never
// back at initial_ms (timers never fire early, so the lower bounds are exact).
TEST(LinkClient, ANameRefusalKeepsTheBackoffGrowingEvenAfterTheSessionCameUp) {
  BlockingPeer host(kPsk, Listen{});
  auto cfg = test_config(host.port());
  cfg.backoff = {40, 2'000, 2.0, 0.0};
  auto client = Client::create(cfg).value();
  client->start();
  std::vector<std::chrono::steady_clock::time_point> accepted;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(host.accept());
    accepted.push_back(std::chrono::steady_clock::now());
    if (i % 2 == 0) {
      ASSERT_TRUE(host.recv_type(proto::MessageType::kHello));
      ASSERT_TRUE(host.send(proto::ErrorMsg{ErrorCode::kNameInUse, "robot name 'pi-test' is already connected"}));
    } else {
      ASSERT_TRUE(host.respond_handshake());
      ASSERT_TRUE(wait_until([&] { return client->status().up; }));
      ASSERT_TRUE(host.send(proto::ErrorMsg{ErrorCode::kNameInUse, "robot name 'pi-test' is already connected"}));
    }
    host.close();
  }
  client->stop();
  const auto gap_ms = [&](int i) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(accepted[i + 1] - accepted[i]).count();
  };
  EXPECT_GE(gap_ms(0), 40);
  EXPECT_GE(gap_ms(1), 80);
  EXPECT_GE(gap_ms(2), 160);  // reset after the session at i = 1 would give 40
  EXPECT_EQ(client->stats().sessions, 2u);
}

TEST(LinkClientConfig, TheRobotNameDefaultsToTheHostnameMadeSafe) {
  auto r = parse_client_config(nlohmann::json{{"psk_hex", std::string(64, 'a')}}, "pi-kitchen");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->robot_name, "pi-kitchen");
  r = parse_client_config(nlohmann::json{{"robot_name", "auto"}, {"psk_hex", std::string(64, 'a')}}, "pi-2");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->robot_name, "pi-2");
  r = parse_client_config(nlohmann::json{{"robot_name", "arm-1"}, {"psk_hex", std::string(64, 'a')}}, "pi-2");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->robot_name, "arm-1");
  EXPECT_EQ(robot_name_from_hostname("..pi lab\n#1").value(), "pi-lab--1");
  EXPECT_EQ(robot_name_from_hostname(std::string(100, 'x')).value().size(), 64u);
  auto none = robot_name_from_hostname("");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("link.robot_name"), std::string::npos);
}

}  // namespace
}  // namespace grasp::link
