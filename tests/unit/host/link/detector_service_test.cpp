// The link server's detector service through real sockets: models made once at create, shared
// workers, round-robin fairness, batching by frame size, stall isolation and shutdown.
#include <atomic>
#include <map>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "grasp/host_link/server.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/fake_detector.hpp"
#include "grasp/testing/wait.hpp"
#include "link_test_helpers.hpp"

namespace grasp::host_link {
namespace {

using grasp::testing::BlockingPeer;
using grasp::testing::Gate;
using grasp::testing::wait_until;

constexpr Box kBox{0.5, 0.5, 0.2, 0.2};

using test::kPsk;
using test::task_for;
using test::test_jpeg;

std::vector<Detection> one_per_query(std::span<const std::string> queries) {
  std::vector<Detection> out;
  for (const auto& q : queries) out.push_back(Detection{q, kBox, 0.9});
  return out;
}

// Holds detect() on the gate of any query it has one for (a robot "in a slow inference").
class QueryGatedDetector final : public perception::Detector {
 public:
  explicit QueryGatedDetector(std::map<std::string, std::shared_ptr<Gate>> gates) : gates_(std::move(gates)) {}
  Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) override {
    if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "invalid image");
    for (const auto& q : queries) {
      auto it = gates_.find(q);
      if (it == gates_.end()) continue;
      Gate& g = *it->second;
      std::unique_lock<std::mutex> l(g.mu);
      ++g.entered;
      g.cv.notify_all();
      g.cv.wait(l, [&] { return !g.closed; });
    }
    return one_per_query(queries);
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "query-gated"; }

 private:
  std::map<std::string, std::shared_ptr<Gate>> gates_;
};

// Lets one detect() through per permit and records whose frame (its first query) it served.
struct Turnstile {
  std::mutex mu;
  std::condition_variable cv;
  int permits = 0;
  std::vector<std::string> served;
  void allow(int n) {
    {
      std::lock_guard<std::mutex> l(mu);
      permits += n;
    }
    cv.notify_all();
  }
  std::size_t entered() {
    std::lock_guard<std::mutex> l(mu);
    return served.size();
  }
  std::vector<std::string> order() {
    std::lock_guard<std::mutex> l(mu);
    return served;
  }
};

class TurnstileDetector final : public perception::Detector {
 public:
  explicit TurnstileDetector(std::shared_ptr<Turnstile> t) : t_(std::move(t)) {}
  Result<std::vector<Detection>> detect(const image::RgbImage&, std::span<const std::string> queries) override {
    std::unique_lock<std::mutex> l(t_->mu);
    t_->served.push_back(queries.empty() ? std::string() : queries[0]);
    t_->cv.notify_all();
    t_->cv.wait(l, [&] { return t_->permits > 0; });
    --t_->permits;
    return one_per_query(queries);
  }
  [[nodiscard]] std::string_view name() const noexcept override { return "turnstile"; }

 private:
  std::shared_ptr<Turnstile> t_;
};

// A backend that gains from batching: takes up to 4 frames at once and records each call's
// size; the first call waits on the gate.
class BatchingDetector final : public perception::Detector {
 public:
  explicit BatchingDetector(std::shared_ptr<Gate> gate) : gate_(std::move(gate)) {}
  Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) override {
    if (!image.valid()) return make_error(ErrorCode::kInvalidArgument, "invalid image");
    return one_per_query(queries);
  }
  std::vector<Result<std::vector<Detection>>> detect_batch(
      std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries) override {
    {
      std::unique_lock<std::mutex> l(gate_->mu);
      ++gate_->entered;
      sizes.push_back(images.size());
      gate_->cv.notify_all();
      gate_->cv.wait(l, [&] { return !gate_->closed; });
    }
    return Detector::detect_batch(images, queries);
  }
  [[nodiscard]] std::size_t max_batch() const noexcept override { return 4; }
  [[nodiscard]] std::string_view name() const noexcept override { return "batching"; }
  std::vector<std::size_t> sizes;  // guarded by the gate's mutex

 private:
  std::shared_ptr<Gate> gate_;
};

using Factory = std::function<Result<std::unique_ptr<perception::Detector>>()>;

ServerConfig test_config(std::size_t detector_workers) {
  ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = 0;
  cfg.psk = kPsk;
  cfg.heartbeat = {100, 5};
  cfg.handshake_timeout_ms = 1000;
  cfg.detector_workers = detector_workers;
  return cfg;
}

std::unique_ptr<Server> start_server(ServerConfig cfg, Factory factory) {
  auto s = Server::create(cfg, std::move(factory)).value();
  EXPECT_TRUE(s->start().ok());
  return s;
}

template <typename D, typename... Args>
Factory factory_of(Args... args) {
  return [args...]() -> Result<std::unique_ptr<perception::Detector>> {
    return std::unique_ptr<perception::Detector>(std::make_unique<D>(args...));
  };
}

// Connects robot `name` and gives it a task detecting `query`.
bool connect_robot(Server& server, BlockingPeer& peer, const std::string& name, const std::string& query) {
  if (!peer.connect(server.port(), kPsk) || !peer.handshake(name)) return false;
  if (!wait_until([&] { return server.send_task(name, task_for(query)).get().ok(); })) return false;
  return peer.recv_type(proto::MessageType::kTask).has_value();
}

// Robot `r` sees `n` server heartbeats (answering each), i.e. the server's I/O for it is alive.
bool heartbeats_flow(BlockingPeer& r, int n) {
  for (int i = 0; i < n; ++i) {
    if (!r.recv_type(proto::MessageType::kHeartbeat, 2000)) return false;
    if (!r.send(proto::HeartbeatMsg{})) return false;
  }
  return true;
}

std::string label_of(const std::optional<proto::RawMessage>& raw) {
  if (!raw) return "<none>";
  auto d = proto::parse_detections(raw->payload);
  return d && !d->detections.empty() ? d->detections[0].label : "<empty>";
}

TEST(DetectorService, ModelsAreMadeOncePerWorkerAtCreateNotPerSession) {
  auto calls = std::make_shared<std::atomic<int>>(0);
  auto server = Server::create(test_config(2), [calls]() -> Result<std::unique_ptr<perception::Detector>> {
                  calls->fetch_add(1);
                  return std::unique_ptr<perception::Detector>(
                      std::make_unique<QueryGatedDetector>(std::map<std::string, std::shared_ptr<Gate>>{}));
                }).value();
  EXPECT_EQ(calls->load(), 2);  // before start(), so before anything is accepted
  ASSERT_TRUE(server->start().ok());
  for (int i = 0; i < 3; ++i) {  // reconnects make no detector
    BlockingPeer robot;
    ASSERT_TRUE(connect_robot(*server, robot, "pi-1", "red objects"));
    robot.send_frame(CameraId::kEffector, 1, 64, 48, test_jpeg());
    EXPECT_EQ(label_of(robot.recv_type(proto::MessageType::kDetections)), "red objects");
  }
  EXPECT_EQ(calls->load(), 2);
  EXPECT_EQ(server->stats().detector_workers, 2u);
  server->stop();
  EXPECT_EQ(server->stats().detector_workers, 0u);
}

TEST(DetectorService, AFactoryFailureFailsCreateWithItsError) {
  auto r = Server::create(test_config(1), []() -> Result<std::unique_ptr<perception::Detector>> {
    return make_error(ErrorCode::kNotFound, "GroundingDINO model /nope.pt: no such file");
  });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_NE(r.error().message.find("/nope.pt: no such file"), std::string::npos);
}

TEST(DetectorService, DetectorWorkersOutOfRangeIsANamedError) {
  ServerConfig c = test_config(0);
  auto r = Server::create(c, factory_of<QueryGatedDetector>(std::map<std::string, std::shared_ptr<Gate>>{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "link.detector_workers: must be in [1, 64], got 0");
}

TEST(DetectorService, ARobotWithAFrameWaitingIsServedBeforeAFasterRobotsNextFrame) {
  auto turn = std::make_shared<Turnstile>();
  auto server = start_server(test_config(1), factory_of<TurnstileDetector>(turn));
  BlockingPeer fast, slow;
  ASSERT_TRUE(connect_robot(*server, fast, "pi-fast", "fast objects"));
  ASSERT_TRUE(connect_robot(*server, slow, "pi-slow", "slow objects"));
  const auto jpeg = test_jpeg();
  auto received = [&](std::uint64_t n) { return wait_until([&] { return server->stats().frames_received == n; }); };
  fast.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return turn->entered() == 1; }));  // the one worker holds fast's frame 1
  slow.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(received(2));
  fast.send_frame(CameraId::kEffector, 2, 64, 48, jpeg);  // waits behind slow's frame
  ASSERT_TRUE(received(3));
  turn->allow(1);
  ASSERT_TRUE(wait_until([&] { return turn->entered() == 2; }));
  fast.send_frame(CameraId::kEffector, 3, 64, 48, jpeg);  // replaces fast's frame 2, still behind slow
  ASSERT_TRUE(received(4));
  turn->allow(100);
  EXPECT_EQ(label_of(fast.recv_type(proto::MessageType::kDetections)), "fast objects");
  EXPECT_EQ(label_of(slow.recv_type(proto::MessageType::kDetections)), "slow objects");
  EXPECT_EQ(label_of(fast.recv_type(proto::MessageType::kDetections)), "fast objects");
  EXPECT_EQ(turn->order(), (std::vector<std::string>{"fast objects", "slow objects", "fast objects"}));
  EXPECT_EQ(server->stats().frames_dropped, 1u);
}

TEST(DetectorService, AStalledDetectorHoldsOnlyItsRobotsFramesWhenThereAreTwoWorkers) {
  auto stall = std::make_shared<Gate>();
  stall->close();
  auto server = start_server(
      test_config(2), factory_of<QueryGatedDetector>(std::map<std::string, std::shared_ptr<Gate>>{{"stuck", stall}}));
  BlockingPeer a, b;
  ASSERT_TRUE(connect_robot(*server, a, "pi-a", "stuck"));
  ASSERT_TRUE(connect_robot(*server, b, "pi-b", "blue objects"));
  const auto jpeg = test_jpeg();
  a.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return stall->entered_count() == 1; }));  // one worker is stuck on a's frame
  a.send_frame(CameraId::kEffector, 2, 64, 48, jpeg);                    // waits: a has a frame in flight
  for (int i = 0; i < 5; ++i) {
    b.send_frame(CameraId::kEffector, 10 + i, 64, 48, jpeg);
    EXPECT_EQ(label_of(b.recv_type(proto::MessageType::kDetections)), "blue objects");
  }
  EXPECT_TRUE(heartbeats_flow(a, 2));
  EXPECT_TRUE(heartbeats_flow(b, 2));
  EXPECT_EQ(stall->entered_count(), 1);  // a's second frame did not take the other worker
  stall->open();
  EXPECT_EQ(label_of(a.recv_type(proto::MessageType::kDetections)), "stuck");
  EXPECT_EQ(label_of(a.recv_type(proto::MessageType::kDetections)), "stuck");
  const auto s = server->stats();
  EXPECT_EQ(s.frames_processed, 7u);
  EXPECT_EQ(s.heartbeat_timeouts, 0u);
}

TEST(DetectorService, WithTwoRobotsStalledOnTwoOfThreeWorkersAThirdIsServedAndHeartbeatsFlow) {
  auto gate_a = std::make_shared<Gate>();
  auto gate_b = std::make_shared<Gate>();
  gate_a->close();
  gate_b->close();
  auto server =
      start_server(test_config(3), factory_of<QueryGatedDetector>(std::map<std::string, std::shared_ptr<Gate>>{
                                       {"a objects", gate_a}, {"b objects", gate_b}}));
  BlockingPeer a, b, c;
  ASSERT_TRUE(connect_robot(*server, a, "pi-a", "a objects"));
  ASSERT_TRUE(connect_robot(*server, b, "pi-b", "b objects"));
  ASSERT_TRUE(connect_robot(*server, c, "pi-c", "c objects"));
  const auto jpeg = test_jpeg();
  a.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return gate_a->entered_count() == 1; }));
  b.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return gate_b->entered_count() == 1; }));
  c.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  EXPECT_EQ(label_of(c.recv_type(proto::MessageType::kDetections)), "c objects");
  EXPECT_TRUE(heartbeats_flow(a, 2));
  EXPECT_TRUE(heartbeats_flow(b, 2));
  gate_b->open();
  EXPECT_EQ(label_of(b.recv_type(proto::MessageType::kDetections)), "b objects");
  gate_a->open();
  EXPECT_EQ(label_of(a.recv_type(proto::MessageType::kDetections)), "a objects");
  const auto s = server->stats();
  EXPECT_EQ(s.frames_processed, 3u);
  EXPECT_EQ(s.frames_handed_off, 3u);  // each found a worker idle
  EXPECT_EQ(s.heartbeat_timeouts, 0u);
}

TEST(DetectorService, WithOneWorkerAStallDelaysFramesButNeverHeartbeats) {
  auto stall = std::make_shared<Gate>();
  stall->close();
  auto server = start_server(
      test_config(1), factory_of<QueryGatedDetector>(std::map<std::string, std::shared_ptr<Gate>>{{"stuck", stall}}));
  BlockingPeer a, b;
  ASSERT_TRUE(connect_robot(*server, a, "pi-a", "stuck"));
  ASSERT_TRUE(connect_robot(*server, b, "pi-b", "blue objects"));
  const auto jpeg = test_jpeg();
  a.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  ASSERT_TRUE(wait_until([&] { return stall->entered_count() == 1; }));
  b.send_frame(CameraId::kEffector, 1, 64, 48, jpeg);
  EXPECT_TRUE(heartbeats_flow(a, 3));  // the network strand never waits on the service
  EXPECT_TRUE(heartbeats_flow(b, 3));
  EXPECT_EQ(server->stats().frames_processed, 0u);
  stall->open();
  EXPECT_EQ(label_of(a.recv_type(proto::MessageType::kDetections)), "stuck");
  EXPECT_EQ(label_of(b.recv_type(proto::MessageType::kDetections)), "blue objects");
  EXPECT_EQ(server->stats().frames_handed_off, 1u);  // only a's frame found the worker idle
  EXPECT_EQ(server->stats().heartbeat_timeouts, 0u);
}

TEST(DetectorService, FramesOfOneSizeFromSeveralRobotsRunInOneBatchInQueueOrder) {
  auto gate = std::make_shared<Gate>();
  gate->close();
  auto det = std::make_shared<BatchingDetector*>(nullptr);
  auto server = start_server(test_config(1), [gate, det]() -> Result<std::unique_ptr<perception::Detector>> {
    auto d = std::make_unique<BatchingDetector>(gate);
    *det = d.get();
    return std::unique_ptr<perception::Detector>(std::move(d));
  });
  const std::vector<std::string> names = {"pi-a", "pi-b", "pi-small", "pi-c", "pi-d"};
  std::vector<BlockingPeer> peers(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    ASSERT_TRUE(connect_robot(*server, peers[i], names[i], names[i] + " objects"));
  }
  const auto big = test_jpeg(64, 48), small = test_jpeg(32, 24);
  peers[0].send_frame(CameraId::kEffector, 1, 64, 48, big);
  ASSERT_TRUE(wait_until([&] { return gate->entered_count() == 1; }));  // the worker holds a's batch of 1
  for (std::size_t i = 1; i < names.size(); ++i) {                      // queued in this order: b, small, c, d
    if (names[i] == "pi-small") {
      peers[i].send_frame(CameraId::kEffector, 1, 32, 24, small);
    } else {
      peers[i].send_frame(CameraId::kEffector, 1, 64, 48, big);
    }
    ASSERT_TRUE(wait_until([&] { return server->stats().frames_received == i + 1; }));
  }
  gate->open();
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(label_of(peers[i].recv_type(proto::MessageType::kDetections)), names[i] + " objects");
  }
  {
    std::lock_guard<std::mutex> l(gate->mu);
    EXPECT_EQ((*det)->sizes, (std::vector<std::size_t>{1, 3, 1}));  // a; b + c + d; the small frame
  }
  const auto s = server->stats();
  EXPECT_EQ(s.detector_batches, 3u);
  EXPECT_EQ(s.detector_batch_frames, 5u);
  EXPECT_EQ(s.frames_processed, 5u);
}

TEST(DetectorService, StopWaitsForTheInferenceInFlightAndItsReplyReachesNothingFreed) {
  auto stall = std::make_shared<Gate>();
  stall->close();
  auto server = start_server(
      test_config(2), factory_of<QueryGatedDetector>(std::map<std::string, std::shared_ptr<Gate>>{{"stuck", stall}}));
  BlockingPeer robot;
  ASSERT_TRUE(connect_robot(*server, robot, "pi-1", "stuck"));
  robot.send_frame(CameraId::kEffector, 1, 64, 48, test_jpeg());
  ASSERT_TRUE(wait_until([&] { return stall->entered_count() == 1; }));
  std::atomic<bool> stopped{false};
  std::thread stopper([&] {
    server->stop();
    stopped = true;
  });
  EXPECT_TRUE(robot.wait_closed());  // the session is closed and its network state released...
  ASSERT_TRUE(wait_until([&] { return server->stats().live_session_objects == 0; }));
  EXPECT_FALSE(stopped.load());  // ...but stop() still waits for the inference in flight
  stall->open();
  stopper.join();
  const auto s = server->stats();
  EXPECT_EQ(s.frames_processed, 1u);  // it finished before stop() returned
  EXPECT_EQ(s.detections_sent, 0u);   // and its reply went nowhere
  EXPECT_EQ(s.detector_workers, 0u);
  server.reset();  // under ASan: nothing touched freed server or session state
}

}  // namespace
}  // namespace grasp::host_link
