// Bad input and faults on loopback, in one process: the real link server (grasp_host_link) with
// a fake detector, scripted raw peers, and the real firmware link client. In every case the
// server counts the error, closes where it should, and a well-behaved robot alongside keeps
// getting replies. Every wait is a bounded condition wait.
#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <cstring>
#include <fstream>
#include <random>

#include "grasp/host_link/server.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/link/client.hpp"
#include "grasp/session/handshake.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/fake_detector.hpp"
#include "grasp/testing/test_task.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp {
namespace {

using grasp::testing::BlockingPeer;
using grasp::testing::FakeDetector;
using grasp::testing::wait_until;

const std::vector<std::uint8_t> kPsk(32, 0x6b);

std::vector<std::uint8_t> test_jpeg() {
  image::RgbImage img;
  img.resize(64, 48);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(i * 13);
  return image::encode_jpeg(img, 80).value();
}

proto::TaskMsg test_task() { return grasp::testing::red_objects_top_shelf_task(1); }

std::size_t rss_bytes() {
  std::ifstream f("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

#if defined(__SANITIZE_ADDRESS__)
// ASan's quarantine keeps freed blocks resident (up to 256 MB), which the bounded-memory test
// would read as growth; leaks are still reported by LeakSanitizer at exit.
extern "C" const char* __asan_default_options() { return "quarantine_size_mb=0"; }
#endif

class LinkFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    host_link::ServerConfig cfg;
    cfg.bind_address = "127.0.0.1";
    cfg.port = 0;
    cfg.psk = kPsk;
    cfg.heartbeat = {100, 5};
    cfg.handshake_timeout_ms = 400;
    cfg.frame_timeout_ms = 300;
    cfg.max_errors_per_session = 4;
    cfg.max_sessions = 64;
    server_ = host_link::Server::create(cfg, []() -> Result<std::unique_ptr<perception::Detector>> {
                return std::unique_ptr<perception::Detector>(
                    std::make_unique<FakeDetector>(Box{0.5, 0.5, 0.1, 0.1}, nullptr));
              }).value();
    ASSERT_TRUE(server_->start().ok());
    server_->set_default_task(test_task());
    jpeg_ = test_jpeg();
    ASSERT_TRUE(good_.connect(server_->port(), kPsk));
    ASSERT_TRUE(good_.handshake("good-robot"));
    ASSERT_TRUE(good_.recv_type(proto::MessageType::kTask));
    ASSERT_TRUE(good_served());
  }

  // The well-behaved robot sends a frame and gets its detections.
  bool good_served() {
    const auto seq = good_.send_frame(CameraId::kEffector, 1, 64, 48, jpeg_);
    for (int i = 0; i < 8; ++i) {
      auto raw = good_.recv_type(proto::MessageType::kDetections, 3000);
      if (!raw) return false;
      auto det = proto::parse_detections(raw->payload);
      if (det && det->frame_sequence == seq) return !det->detections.empty();
    }
    return false;
  }

  std::unique_ptr<host_link::Server> server_;
  BlockingPeer good_;
  std::vector<std::uint8_t> jpeg_;
};

TEST_F(LinkFaults, GarbageBytesAreCountedAndTheConnectionClosed) {
  BlockingPeer bad;
  ASSERT_TRUE(bad.connect(server_->port(), kPsk));
  std::mt19937 rng(1);
  std::vector<std::uint8_t> junk(4096);
  for (auto& b : junk) b = static_cast<std::uint8_t>(rng() & 0x3F);  // no 'G' (0x47): never a magic
  bad.send_bytes(junk);
  EXPECT_TRUE(bad.wait_closed());
  EXPECT_GE(server_->stats().errors(ErrorCode::kBadMagic), 1u);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, OversizedLengthFieldIsRefusedBeforeAllocating) {
  BlockingPeer bad;
  ASSERT_TRUE(bad.connect(server_->port(), kPsk));
  auto frame = bad.encode(proto::HeartbeatMsg{});
  const std::uint32_t huge = 0x7FFFFFF0u;  // 2 GiB
  std::memcpy(frame.data() + proto::kOffLength, &huge, 4);
  bad.send_bytes(frame);
  EXPECT_TRUE(bad.wait_closed());
  EXPECT_EQ(server_->stats().errors(ErrorCode::kTooLarge), 1u);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, BadCrcIsCountedAndTheConnectionClosed) {
  BlockingPeer bad;
  ASSERT_TRUE(bad.connect(server_->port(), kPsk));
  proto::Hello hello;
  hello.role = proto::Role::kFirmware;
  hello.robot_name = "crc";
  hello.nonce = proto::make_nonce();
  auto frame = bad.encode(hello);
  frame[proto::kHeaderSize + 3] ^= 0x01;  // one payload bit
  bad.send_bytes(frame);
  EXPECT_TRUE(bad.wait_closed());
  EXPECT_EQ(server_->stats().errors(ErrorCode::kBadCrc), 1u);
  EXPECT_EQ(server_->stats().sessions_up, 1u);  // only the good robot
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, UnauthenticatedHelloIsRefused) {
  BlockingPeer bad;
  ASSERT_TRUE(bad.connect(server_->port(), {}));  // no key: unsigned frames
  EXPECT_FALSE(bad.handshake("intruder", false, 1000));
  EXPECT_TRUE(bad.wait_closed());
  EXPECT_GE(server_->stats().errors(ErrorCode::kBadAuth), 1u);
  EXPECT_EQ(server_->stats().sessions_up, 1u);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, WrongKeyIsRefused) {
  BlockingPeer bad;
  ASSERT_TRUE(bad.connect(server_->port(), std::vector<std::uint8_t>(32, 0x6c)));
  EXPECT_FALSE(bad.handshake("intruder", false, 1000));
  EXPECT_TRUE(bad.wait_closed());
  EXPECT_GE(server_->stats().errors(ErrorCode::kBadAuth), 1u);
  EXPECT_EQ(server_->stats().sessions_up, 1u);
  EXPECT_TRUE(good_served());
}

// One session with either tag algorithm: a frame sent again byte for byte is a replay, never
// reaches the detector, and the other robot is still served.
void expect_replay_rejected(host_link::Server& server, std::uint16_t port, bool poly1305,
                            const std::vector<std::uint8_t>& jpeg) {
  BlockingPeer robot;
  robot.offer_poly1305 = poly1305;
  ASSERT_TRUE(robot.connect(port, kPsk) && robot.handshake("robot-2"));
  ASSERT_EQ(robot.tag(), poly1305 ? proto::TagAlgorithm::kChaCha20Poly1305 : proto::TagAlgorithm::kHmacSha256);
  const std::size_t before = robot.sent().size();
  robot.send_frame(CameraId::kEffector, 5, 64, 48, jpeg);
  const std::vector<std::uint8_t> frame(robot.sent().begin() + static_cast<std::ptrdiff_t>(before), robot.sent().end());
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kDetections));
  const auto processed = server.stats().frames_processed;
  const auto replays = server.stats().errors(ErrorCode::kReplay);
  robot.send_bytes(frame);  // the same signed bytes again
  auto err = robot.recv_type(proto::MessageType::kError);
  ASSERT_TRUE(err);
  EXPECT_EQ(proto::parse_error(err->payload)->code, ErrorCode::kReplay);
  EXPECT_EQ(server.stats().errors(ErrorCode::kReplay), replays + 1);
  EXPECT_EQ(server.stats().frames_processed, processed);
}

TEST_F(LinkFaults, ReplayedFrameInsideASessionIsRejected) {
  expect_replay_rejected(*server_, server_->port(), /*poly1305=*/false, jpeg_);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, ReplayedFrameInsideAPoly1305SessionIsRejected) {
  expect_replay_rejected(*server_, server_->port(), /*poly1305=*/true, jpeg_);
  EXPECT_TRUE(good_served());
}

// A session that negotiated F16 refuses an HMAC-tagged frame even under the right session key
// (no downgrade inside a session), and refuses the host's own frames reflected back at it
// (each direction has its own key). Neither reaches the detector.
TEST_F(LinkFaults, APoly1305SessionRefusesHmacFramesAndItsOwnReflectedFrames) {
  BlockingPeer robot;
  robot.offer_poly1305 = true;
  ASSERT_TRUE(robot.connect(server_->port(), kPsk) && robot.handshake("robot-2"));
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));  // a host frame to reflect
  const auto processed = server_->stats().frames_processed;
  const auto bad_auth = server_->stats().errors(ErrorCode::kBadAuth);

  auto hmac = proto::Encoder::create({1, robot.session_key(), 1000, {}}).value();
  std::vector<std::uint8_t> downgraded;
  ASSERT_TRUE(proto::encode_frame_into(hmac, CameraId::kEffector, 5, 64, 48, jpeg_, downgraded).ok());
  robot.send_bytes(downgraded);
  auto err = robot.recv_type(proto::MessageType::kError);
  ASSERT_TRUE(err);
  EXPECT_EQ(proto::parse_error(err->payload)->code, ErrorCode::kBadAuth);

  robot.send_bytes(robot.received());  // HelloAck (PSK) and Task (host->robot key), back to the host
  ASSERT_TRUE(wait_until([&] { return server_->stats().errors(ErrorCode::kBadAuth) >= bad_auth + 3; }));
  EXPECT_EQ(server_->stats().frames_processed, processed);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, RecordedSessionReplayedOnANewConnectionNeverComesUp) {
  std::vector<std::uint8_t> recording;
  {
    BlockingPeer robot;
    ASSERT_TRUE(robot.connect(server_->port(), kPsk) && robot.handshake("robot-3"));
    robot.send_frame(CameraId::kEffector, 5, 64, 48, jpeg_);
    ASSERT_TRUE(robot.recv_type(proto::MessageType::kDetections));
    recording = robot.sent();
  }
  ASSERT_TRUE(wait_until([&] { return server_->stats().active_connections == 1; }));
  const auto up_before = server_->stats().sessions_up;
  // The recorded Hello is validly PSK-signed and gets a fresh HelloAck; everything after it was
  // signed with the old session's key and fails authentication under the new one.
  std::uint32_t hello_len = 0;
  std::memcpy(&hello_len, recording.data() + proto::kOffLength, 4);
  const auto hello_size = static_cast<std::ptrdiff_t>(proto::frame_size(hello_len, true));
  BlockingPeer replayer;
  ASSERT_TRUE(replayer.connect(server_->port(), kPsk));
  replayer.send_bytes(std::vector<std::uint8_t>(recording.begin(), recording.begin() + hello_size));
  ASSERT_TRUE(replayer.recv_type(proto::MessageType::kHelloAck));
  replayer.send_bytes(std::vector<std::uint8_t>(recording.begin() + hello_size, recording.end()));
  EXPECT_TRUE(replayer.wait_closed());
  EXPECT_EQ(server_->stats().sessions_up, up_before);
  EXPECT_GE(server_->stats().errors(ErrorCode::kBadAuth), 1u);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, SlowLorisIsTimedOutWhileOthersAreServed) {
  BlockingPeer loris;
  ASSERT_TRUE(loris.connect(server_->port(), kPsk) && loris.handshake("loris"));
  loris.answer_heartbeats = false;
  std::vector<std::uint8_t> out;
  proto::Encoder enc;
  (void)proto::encode_frame_into(enc, CameraId::kEffector, 1, 64, 48, jpeg_, out);
  // The header, then one byte at a time while the good robot keeps working.
  loris.send_bytes(std::vector<std::uint8_t>(out.begin(), out.begin() + proto::kHeaderSize));
  std::size_t off = proto::kHeaderSize;
  bool closed = false;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  auto last_byte = std::chrono::steady_clock::now();
  while (!closed && std::chrono::steady_clock::now() < until) {
    EXPECT_TRUE(good_served());
    // One byte per 20 ms: the frame would take seconds to complete, the timeout is 300 ms.
    if (off < out.size() && std::chrono::steady_clock::now() - last_byte > std::chrono::milliseconds(20)) {
      loris.send_bytes({out[off++]});
      last_byte = std::chrono::steady_clock::now();
    }
    closed = server_->stats().slow_peer_timeouts >= 1;
  }
  EXPECT_LT(off, out.size());  // it really was incomplete
  EXPECT_TRUE(closed);
  EXPECT_TRUE(loris.wait_closed());
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, SilentHandshakeIsTimedOut) {
  BlockingPeer idle;
  ASSERT_TRUE(idle.connect(server_->port(), kPsk));
  EXPECT_TRUE(idle.wait_closed());
  EXPECT_EQ(server_->stats().handshake_timeouts, 1u);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, CorruptJpegGetsAnErrorAndTheSessionContinues) {
  auto broken = jpeg_;
  for (std::size_t i = broken.size() / 3; i < broken.size() - 2; ++i) broken[i] = 0xFF;  // destroy the scan
  const auto seq = good_.send_frame(CameraId::kEffector, 1, 64, 48, broken);
  auto err = good_.recv_type(proto::MessageType::kError);
  ASSERT_TRUE(err);
  auto e = proto::parse_error(err->payload);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("frame " + std::to_string(seq)), std::string::npos);
  EXPECT_EQ(server_->stats().jpeg_errors, 1u);
  EXPECT_TRUE(good_served());
}

TEST_F(LinkFaults, ThousandConnectDisconnectCyclesKeepMemoryBounded) {
  auto cycle = [&](int i) {
    BlockingPeer p;
    ASSERT_TRUE(p.connect(server_->port(), kPsk));
    if (i % 2 == 0) {
      ASSERT_TRUE(p.handshake("cycler-" + std::to_string(i % 7)));
    }
  };
  for (int i = 0; i < 100; ++i) cycle(i);  // warm-up: allocator pools, spdlog buffers
  ASSERT_TRUE(wait_until([&] { return server_->stats().active_connections == 1; }, 10'000));
  const std::size_t rss_before = rss_bytes();
  for (int i = 0; i < 1000; ++i) {
    cycle(i);
    // The well-behaved robot keeps talking (and is served) throughout, so a slow run -- a loaded
    // CI machine, a sanitizer build -- never lets its heartbeat window lapse.
    if (i % 100 == 99) {
      ASSERT_TRUE(good_served()) << "after cycle " << i;
    }
  }
  ASSERT_TRUE(wait_until([&] { return server_->stats().active_connections == 1; }, 20'000));
  ASSERT_TRUE(wait_until([&] { return server_->stats().live_session_objects == 1; }, 20'000));
  const std::size_t rss_after = rss_bytes();
  EXPECT_GE(server_->stats().connections_accepted, 1101u);
  // 1000 sessions each hold a 64 KiB read buffer and a worker: leaking them would be > 60 MB.
  EXPECT_LT(rss_after, rss_before + std::size_t{8} * 1024 * 1024)
      << "RSS grew from " << rss_before << " to " << rss_after;
  EXPECT_TRUE(good_served());
}

// The real client and server: Poly1305 tags when both offer them (the default), HMAC-SHA256
// when the firmware is told not to offer them. Frames are answered either way.
TEST_F(LinkFaults, RealClientNegotiatesPoly1305ByDefaultAndHmacWhenItDoesNotOfferIt) {
  for (const bool offer : {true, false}) {
    link::ClientConfig cc;
    cc.port = server_->port();
    cc.psk = kPsk;
    cc.robot_name = offer ? "pi-poly" : "pi-hmac";
    cc.backoff = {5, 20, 2.0, 0.0};
    if (!offer) std::erase(cc.capabilities, std::string(session::kCapabilityTagPoly1305));
    auto client = link::Client::create(cc).value();
    client->start();
    ASSERT_TRUE(wait_until([&] { return client->status().up; })) << offer;
    const auto want = offer ? proto::TagAlgorithm::kChaCha20Poly1305 : proto::TagAlgorithm::kHmacSha256;
    EXPECT_EQ(client->status().tag, want);
    bool seen = false;
    for (const auto& s : server_->sessions()) {
      if (s.robot == cc.robot_name) {
        EXPECT_EQ(s.tag, want);
        seen = true;
      }
    }
    EXPECT_TRUE(seen);
    const auto sent_before = server_->stats().detections_sent;
    client->submit_frame(CameraId::kEffector, 1, 64, 48, jpeg_);
    ASSERT_TRUE(wait_until([&] { return client->detections(CameraId::kEffector).refresh(); })) << offer;
    EXPECT_GT(server_->stats().detections_sent, sent_before);
    EXPECT_EQ(client->stats().decode_errors, 0u);
    client->stop();
  }
  EXPECT_TRUE(good_served());
}

// The firmware side: a host with the wrong key (or none) can never hand the robot a task.
TEST_F(LinkFaults, FirmwareNeverAcceptsATaskFromAnUnauthenticatedHost) {
  // A raw "host" listening socket is emulated by the real server with another key.
  host_link::ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = 0;
  cfg.psk = std::vector<std::uint8_t>(32, 0x01);
  auto rogue = host_link::Server::create(cfg, []() -> Result<std::unique_ptr<perception::Detector>> {
                 return std::unique_ptr<perception::Detector>(std::make_unique<FakeDetector>(Box{}, nullptr));
               }).value();
  ASSERT_TRUE(rogue->start().ok());
  rogue->set_default_task(test_task());
  link::ClientConfig cc;
  cc.port = rogue->port();
  cc.psk = kPsk;
  cc.robot_name = "pi";
  cc.backoff = {5, 20, 2.0, 0.0};
  auto client = link::Client::create(cc).value();
  client->start();
  ASSERT_TRUE(wait_until([&] { return client->stats().handshake_failures >= 3; }));
  EXPECT_FALSE(client->tasks().refresh());
  EXPECT_EQ(client->stats().tasks_received, 0u);
  EXPECT_EQ(client->stats().sessions, 0u);
  EXPECT_EQ(rogue->stats().sessions_up, 0u);
}

}  // namespace
}  // namespace grasp
