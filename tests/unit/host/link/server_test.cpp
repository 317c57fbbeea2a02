#include "grasp/host_link/server.hpp"
#include "link_test_helpers.hpp"

#include <algorithm>
#include <mutex>

#include <gtest/gtest.h>

#include "grasp/image/jpeg.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/fake_detector.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp::host_link {
namespace {

using grasp::testing::BlockingPeer;
using grasp::testing::FakeDetector;
using grasp::testing::Gate;
using grasp::testing::wait_until;

using test::kPsk;
using test::kTopShelf;
using test::task_for;
using test::test_jpeg;

struct Fixture {
  explicit Fixture(const std::shared_ptr<Gate>& gate = nullptr, ServerConfig cfg = {},
                   std::shared_ptr<ServerObserver> observer = nullptr) {
    cfg.bind_address = "127.0.0.1";
    cfg.port = 0;
    cfg.psk = kPsk;
    cfg.heartbeat = {100, 5};
    cfg.handshake_timeout_ms = 1000;
    server = Server::create(cfg, [gate]() -> Result<std::unique_ptr<perception::Detector>> {
               return std::unique_ptr<perception::Detector>(std::make_unique<FakeDetector>(kTopShelf, gate));
             }).value();
    server->set_observer(std::move(observer));
    EXPECT_TRUE(server->start().ok());
  }
  std::unique_ptr<Server> server;
};

proto::DetectionsMsg parse_det(const proto::RawMessage& raw) { return proto::parse_detections(raw.payload).value(); }

TEST(LinkServer, ConfigValidationNamesTheKey) {
  ServerConfig c;
  c.psk = kPsk;
  c.max_sessions = 0;
  auto r = Server::create(
      c, [] { return Result<std::unique_ptr<perception::Detector>>(make_error(ErrorCode::kInternal, "x")); });
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("link.max_sessions"), std::string::npos);
  c.max_sessions = 4;
  c.psk = {};
  r = Server::create(
      c, [] { return Result<std::unique_ptr<perception::Detector>>(make_error(ErrorCode::kInternal, "x")); });
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("link.psk_hex"), std::string::npos);
  c.psk = kPsk;
  c.bind_address = "not-an-ip";
  r = Server::create(
      c, [] { return Result<std::unique_ptr<perception::Detector>>(make_error(ErrorCode::kInternal, "x")); });
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("link.bind"), std::string::npos);
}

TEST(LinkServer, RobotReceivesTheDefaultTaskWhenItsSessionComesUp) {
  Fixture f;
  f.server->set_default_task(task_for("red objects", 5));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk));
  ASSERT_TRUE(robot.handshake("pi-1"));
  auto raw = robot.recv_type(proto::MessageType::kTask);
  ASSERT_TRUE(raw);
  auto task = proto::parse_task(raw->payload);
  ASSERT_TRUE(task);
  EXPECT_EQ(task->task_id, 5u);
  EXPECT_EQ(task->goal.groups.at(0).query, "red objects");
  EXPECT_EQ(f.server->stats().tasks_sent, 1u);
}

TEST(LinkServer, ShelfFrameGetsDetectionsSimilarityAndTimings) {
  Fixture f;
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk));
  ASSERT_TRUE(robot.handshake("pi-1"));
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  const auto jpeg = test_jpeg();

  const auto seq = robot.send_frame(CameraId::kShelf, 1000, 64, 48, jpeg);
  auto raw = robot.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(raw);
  auto det = parse_det(*raw);
  EXPECT_EQ(det.frame_sequence, seq);
  EXPECT_EQ(det.camera, CameraId::kShelf);
  ASSERT_EQ(det.detections.size(), 1u);
  EXPECT_EQ(det.detections[0].label, "red objects");
  // The fake detector reports the object exactly at the goal box: S = (IoU 1 + 1 - 0) / 2 = 1.
  EXPECT_NEAR(det.goal_similarity, 1.0, 1e-9);
  EXPECT_GT(det.timings.decode_us + det.timings.inference_us, 0u);

  // Effector frames carry no similarity (S is a property of the shelf view).
  robot.send_frame(CameraId::kEffector, 2000, 64, 48, jpeg);
  raw = robot.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(raw);
  det = parse_det(*raw);
  EXPECT_EQ(det.camera, CameraId::kEffector);
  EXPECT_EQ(det.goal_similarity, 0.0);
  const auto s = f.server->stats();
  EXPECT_EQ(s.frames_received, 2u);
  EXPECT_EQ(s.detections_sent, 2u);
}

TEST(LinkServer, ARobotOfferingPoly1305TagsGetsThemWithOneKeyPerDirection) {
  Fixture f;
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;
  robot.offer_poly1305 = true;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk));
  ASSERT_TRUE(robot.handshake("pi-1"));
  EXPECT_EQ(robot.tag(), proto::TagAlgorithm::kChaCha20Poly1305);
  // The Task arrives and verifies under the host->robot key: the peer's decoder accepts only F16 tags.
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  const auto seq = robot.send_frame(CameraId::kShelf, 1000, 64, 48, test_jpeg());
  auto raw = robot.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(raw);
  EXPECT_TRUE(raw->authenticated);
  EXPECT_TRUE(raw->header.is_poly1305());
  EXPECT_EQ(parse_det(*raw).frame_sequence, seq);
  ASSERT_TRUE(wait_until([&] { return f.server->sessions().size() == 1 && f.server->sessions()[0].up; }));
  EXPECT_EQ(f.server->sessions()[0].tag, proto::TagAlgorithm::kChaCha20Poly1305);
  EXPECT_EQ(f.server->stats().detections_sent, 1u);
}

TEST(LinkServer, ARobotThatDoesNotOfferPoly1305KeepsHmacTags) {
  Fixture f;
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;  // an older firmware: no "tag.chacha20-poly1305" in its Hello
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk));
  ASSERT_TRUE(robot.handshake("pi-1"));
  EXPECT_EQ(robot.tag(), proto::TagAlgorithm::kHmacSha256);
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  robot.send_frame(CameraId::kShelf, 1000, 64, 48, test_jpeg());
  auto raw = robot.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(raw);
  EXPECT_TRUE(raw->authenticated);
  EXPECT_FALSE(raw->header.is_poly1305());
  ASSERT_TRUE(wait_until([&] { return f.server->sessions().size() == 1; }));
  EXPECT_EQ(f.server->sessions()[0].tag, proto::TagAlgorithm::kHmacSha256);
}

TEST(LinkServer, NewestFrameWinsWhenInferenceIsSlowerThanTheFrameRate) {
  auto gate = std::make_shared<Gate>();
  gate->close();
  Fixture f(gate);
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk));
  ASSERT_TRUE(robot.handshake("pi-1"));
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  const auto jpeg = test_jpeg();
  const auto first = robot.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return gate->entered_count() == 1; }));  // frame 1 is in inference
  std::uint32_t last = 0;
  for (int i = 0; i < 4; ++i) last = robot.send_frame(CameraId::kEffector, 2 + i, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return f.server->stats().frames_received == 5; }));
  gate->open();
  auto a = robot.recv_type(proto::MessageType::kDetections);
  auto b = robot.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(parse_det(*a).frame_sequence, first);
  EXPECT_EQ(parse_det(*b).frame_sequence, last);  // frames 2..4 were overwritten
  EXPECT_EQ(f.server->stats().frames_dropped, 3u);
  EXPECT_FALSE(robot.recv_type(proto::MessageType::kDetections, 200));
}

TEST(LinkServer, AShelfFrameNeverDropsTheEffectorFrameWaitingForInference) {
  auto gate = std::make_shared<Gate>();
  gate->close();
  Fixture f(gate);
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk) && robot.handshake("pi-1"));
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  const auto jpeg = test_jpeg();
  robot.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return gate->entered_count() == 1; }));  // busy with frame 1
  const auto effector = robot.send_frame(CameraId::kEffector, 2, 64, 48, jpeg);
  const auto shelf = robot.send_frame(CameraId::kShelf, 3, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return f.server->stats().frames_received == 3; }));
  gate->open();
  std::vector<std::uint32_t> answered;
  for (int i = 0; i < 3; ++i) {
    auto r = robot.recv_type(proto::MessageType::kDetections);
    ASSERT_TRUE(r);
    answered.push_back(parse_det(*r).frame_sequence);
  }
  // Both waiting frames are answered (one slot per camera); nothing was dropped.
  EXPECT_NE(std::find(answered.begin(), answered.end(), effector), answered.end());
  EXPECT_NE(std::find(answered.begin(), answered.end(), shelf), answered.end());
  EXPECT_EQ(f.server->stats().frames_dropped, 0u);
}

// Robot `r` sees `n` server heartbeats (answering each), i.e. the server's I/O for it is alive.
bool heartbeats_flow(BlockingPeer& r, int n) {
  for (int i = 0; i < n; ++i) {
    if (!r.recv_type(proto::MessageType::kHeartbeat, 2000)) return false;
    if (!r.send(proto::HeartbeatMsg{})) return false;
  }
  return true;
}

TEST(LinkServer, WithTwoIoThreadsDropsAreCountedAndHeartbeatsFlowWhileTheDetectorIsBlocked) {
  auto gate = std::make_shared<Gate>();
  gate->close();
  ServerConfig cfg;
  cfg.io_threads = 2;
  Fixture f(gate, cfg);
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk) && robot.handshake("pi-1"));
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  const auto jpeg = test_jpeg();
  const auto first = robot.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return gate->entered_count() == 1; }));  // frame 1 is in inference
  std::uint32_t last = 0;
  for (int i = 0; i < 4; ++i) last = robot.send_frame(CameraId::kEffector, 2 + i, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return f.server->stats().frames_received == 5; }));
  // Inference runs on the detector service, never on a network thread.
  EXPECT_TRUE(heartbeats_flow(robot, 3));
  EXPECT_EQ(f.server->stats().heartbeat_timeouts, 0u);
  gate->open();
  auto a = robot.recv_type(proto::MessageType::kDetections);
  auto b = robot.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(parse_det(*a).frame_sequence, first);
  EXPECT_EQ(parse_det(*b).frame_sequence, last);  // frames 2..4 were overwritten
  const auto s = f.server->stats();
  EXPECT_EQ(s.frames_dropped, 3u);
  EXPECT_EQ(s.frames_processed, 2u);
  EXPECT_FALSE(robot.recv_type(proto::MessageType::kDetections, 200));
}

TEST(LinkServer, CorruptJpegGetsAnErrorReplyAndTheSessionGoesOn) {
  Fixture f;
  f.server->set_default_task(task_for("red objects"));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk));
  ASSERT_TRUE(robot.handshake("pi-1"));
  auto jpeg = test_jpeg();
  auto broken = jpeg;
  broken.resize(broken.size() / 2);  // truncated scan
  robot.send_frame(CameraId::kEffector, 1, 64, 48, broken);
  auto err = robot.recv_type(proto::MessageType::kError);
  ASSERT_TRUE(err);
  auto e = proto::parse_error(err->payload);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("corrupt JPEG"), std::string::npos);
  robot.send_frame(CameraId::kEffector, 2, 64, 48, jpeg);
  EXPECT_TRUE(robot.recv_type(proto::MessageType::kDetections));
  EXPECT_EQ(f.server->stats().jpeg_errors, 1u);
}

TEST(LinkServer, SessionsAreIsolatedEachDetectsItsOwnQueries) {
  Fixture f;
  BlockingPeer a, b;
  ASSERT_TRUE(a.connect(f.server->port(), kPsk) && a.handshake("pi-a"));
  ASSERT_TRUE(b.connect(f.server->port(), kPsk) && b.handshake("pi-b"));
  ASSERT_TRUE(wait_until([&] { return f.server->stats().sessions_up == 2; }));
  ASSERT_TRUE(f.server->send_task("pi-a", task_for("red objects")).get().ok());
  ASSERT_TRUE(f.server->send_task("pi-b", task_for("blue objects")).get().ok());
  ASSERT_TRUE(a.recv_type(proto::MessageType::kTask));
  ASSERT_TRUE(b.recv_type(proto::MessageType::kTask));
  const auto jpeg = test_jpeg();
  a.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  b.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  auto da = a.recv_type(proto::MessageType::kDetections);
  auto db = b.recv_type(proto::MessageType::kDetections);
  ASSERT_TRUE(da && db);
  EXPECT_EQ(parse_det(*da).detections.at(0).label, "red objects");
  EXPECT_EQ(parse_det(*db).detections.at(0).label, "blue objects");
  auto infos = f.server->sessions();
  ASSERT_EQ(infos.size(), 2u);
  for (const auto& i : infos) EXPECT_EQ(i.frames_received, 1u);
}

TEST(LinkServer, OperatorTaskReachesTheNamedRobotAndAnUnknownRobotIsNotFound) {
  Fixture f;
  BlockingPeer robot, op, op2;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk) && robot.handshake("pi-1"));
  ASSERT_TRUE(op.connect(f.server->port(), kPsk) && op.handshake("pi-1", /*as_operator=*/true));
  ASSERT_TRUE(op.send(task_for("green objects", 9)));
  auto ack = op.recv_type(proto::MessageType::kError);
  ASSERT_TRUE(ack);
  EXPECT_EQ(proto::parse_error(ack->payload)->code, ErrorCode::kOk);
  auto t = robot.recv_type(proto::MessageType::kTask);
  ASSERT_TRUE(t);
  EXPECT_EQ(proto::parse_task(t->payload)->task_id, 9u);

  ASSERT_TRUE(op2.connect(f.server->port(), kPsk) && op2.handshake("nobody", true));
  ASSERT_TRUE(op2.send(task_for("green objects", 10)));
  ack = op2.recv_type(proto::MessageType::kError);
  ASSERT_TRUE(ack);
  EXPECT_EQ(proto::parse_error(ack->payload)->code, ErrorCode::kNotFound);
  EXPECT_EQ(f.server->stats().operator_tasks, 2u);
  EXPECT_FALSE(f.server->send_task("nobody", task_for("x")).get().ok());
}

TEST(LinkServer, ReconnectingRobotReplacesItsDeadOldSessionAndGetsItsTaskAgain) {
  Fixture f;
  BlockingPeer first;
  ASSERT_TRUE(first.connect(f.server->port(), kPsk) && first.handshake("pi-1"));
  ASSERT_TRUE(wait_until([&] { return f.server->stats().sessions_up == 1; }));
  ASSERT_TRUE(f.server->send_task("pi-1", task_for("red objects", 3)).get().ok());
  // The old connection goes silent (a robot that lost its link): the name frees once the
  // server's watchdog declares it dead.
  ASSERT_TRUE(wait_until([&] { return f.server->stats().heartbeat_timeouts == 1; }));
  BlockingPeer second;
  ASSERT_TRUE(second.connect(f.server->port(), kPsk) && second.handshake("pi-1"));
  auto t = second.recv_type(proto::MessageType::kTask);
  ASSERT_TRUE(t);
  EXPECT_EQ(proto::parse_task(t->payload)->task_id, 3u);
  EXPECT_TRUE(first.wait_closed());
  ASSERT_TRUE(wait_until([&] { return f.server->stats().active_connections == 1; }));
}

TEST(LinkServer, TelemetryStateIsTrackedPerSession) {
  Fixture f;
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk) && robot.handshake("pi-1"));
  proto::TelemetryMsg tm;
  tm.fsm_state = "APPROACH";
  ASSERT_TRUE(robot.send(tm));
  ASSERT_TRUE(wait_until([&] { return f.server->stats().telemetry_received == 1; }));
  auto infos = f.server->sessions();
  ASSERT_EQ(infos.size(), 1u);
  EXPECT_EQ(infos[0].fsm_state, "APPROACH");
}

// Records what the observer hook reports (called from the worker and network threads).
struct RecordingObserver final : ServerObserver {
  struct Seen {
    std::string robot;
    std::uint32_t task_id;
    CameraId camera;
    std::uint64_t capture_us;
    std::size_t jpeg_bytes;
    std::size_t detections;
    double similarity;
  };
  void on_frame(const FrameRecord& r) noexcept override {
    std::lock_guard<std::mutex> lock(mu);
    frames.push_back({r.robot, r.task_id, r.frame.camera, r.frame.capture_time_us, r.frame.jpeg.size(),
                      r.reply.detections.size(), r.reply.goal_similarity});
  }
  void on_telemetry(const std::string& robot, const proto::TelemetryMsg& t) noexcept override {
    std::lock_guard<std::mutex> lock(mu);
    states.push_back(robot + ":" + t.fsm_state);
  }
  std::vector<Seen> snapshot_frames() {
    std::lock_guard<std::mutex> lock(mu);
    return frames;
  }
  std::vector<std::string> snapshot_states() {
    std::lock_guard<std::mutex> lock(mu);
    return states;
  }
  std::mutex mu;
  std::vector<Seen> frames;
  std::vector<std::string> states;
};

TEST(LinkServer, ObserverSeesEachAnsweredFrameWithItsReplyAndEveryTelemetry) {
  auto obs = std::make_shared<RecordingObserver>();
  Fixture f(nullptr, {}, obs);
  f.server->set_default_task(task_for("red objects", 9));
  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(f.server->port(), kPsk) && robot.handshake("pi-7"));
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));
  const auto jpeg = test_jpeg();
  robot.send_frame(CameraId::kShelf, 4242, 64, 48, jpeg);
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kDetections));
  // A corrupt JPEG is answered with an Error and is not reported as an answered frame.
  std::vector<std::uint8_t> bad = jpeg;
  bad.resize(bad.size() / 2);
  robot.send_frame(CameraId::kEffector, 5000, 64, 48, bad);
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kError));
  proto::TelemetryMsg tm;
  tm.fsm_state = "SEARCH";
  ASSERT_TRUE(robot.send(tm));
  ASSERT_TRUE(wait_until([&] { return obs->snapshot_states().size() == 1; }));

  const auto frames = obs->snapshot_frames();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].robot, "pi-7");
  EXPECT_EQ(frames[0].task_id, 9u);
  EXPECT_EQ(frames[0].camera, CameraId::kShelf);
  EXPECT_EQ(frames[0].capture_us, 4242u);
  EXPECT_EQ(frames[0].jpeg_bytes, jpeg.size());
  EXPECT_EQ(frames[0].detections, 1u);
  EXPECT_NEAR(frames[0].similarity, 1.0, 1e-9);
  EXPECT_EQ(obs->snapshot_states().at(0), "pi-7:SEARCH");
}

TEST(LinkServer, StopClosesEverySessionAndFreesThem) {
  Fixture f;
  BlockingPeer a, b;
  ASSERT_TRUE(a.connect(f.server->port(), kPsk) && a.handshake("pi-a"));
  ASSERT_TRUE(b.connect(f.server->port(), kPsk) && b.handshake("pi-b"));
  ASSERT_TRUE(wait_until([&] { return f.server->stats().sessions_up == 2; }));
  f.server->stop();
  EXPECT_TRUE(a.wait_closed());
  EXPECT_TRUE(b.wait_closed());
  EXPECT_EQ(f.server->stats().live_session_objects, 0u);
}

}  // namespace
}  // namespace grasp::host_link
