// The firmware's control FSM fed by the real link, in one process: the host is killed mid-
// approach (the arm holds within one tick of stale_after and does not move on stale data), then
// restarted on the same port (the firmware reconnects by itself and resumes the same task).
//
// Time: the loop runs on a virtual clock advanced by exactly one tick period per tick, and the
// link client stamps capture/receive times on the same clock, so the timing assertions are exact;
// cross-thread waits (for a reply, for the reconnect) are bounded condition waits.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>

#include "grasp/app/bridge.hpp"
#include "grasp/control/config.hpp"
#include "grasp/host_link/server.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/link/client.hpp"
#include "grasp/testing/fake_detector.hpp"
#include "grasp/testing/test_task.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp {
namespace {

using grasp::testing::FakeDetector;
using grasp::testing::wait_until;

const std::vector<std::uint8_t> kPsk(32, 0x4d);
constexpr std::int64_t kTickUs = 20'000;  // 50 Hz loop

proto::TaskMsg test_task() { return grasp::testing::red_objects_top_shelf_task(11); }

std::unique_ptr<host_link::Server> start_host(std::uint16_t port,
                                              const std::shared_ptr<grasp::testing::Gate>& gate = nullptr) {
  host_link::ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = port;
  cfg.psk = kPsk;
  // Centred and small: aligned at once, never "close", so the arm stays in APPROACH.
  auto server =
      host_link::Server::create(cfg, [gate]() -> Result<std::unique_ptr<perception::Detector>> {
        return std::unique_ptr<perception::Detector>(std::make_unique<FakeDetector>(Box{0.5, 0.5, 0.05, 0.05}, gate));
      }).value();
  if (!server->start()) return nullptr;
  server->set_default_task(test_task());
  return server;
}

struct Robot {
  Robot(std::uint16_t port, std::atomic<std::int64_t>& clock, int heartbeat_miss_limit = 3)
      : now(clock), bridge(calib::ShelfCalibration{}) {
    link::ClientConfig cc;
    cc.heartbeat.miss_limit = heartbeat_miss_limit;
    cc.port = port;
    cc.psk = kPsk;
    cc.robot_name = "pi-fsm";
    cc.backoff = {10, 50, 2.0, 0.0};
    cc.now_us = [&clock] { return clock.load(); };
    client = link::Client::create(cc).value();
    control::ControlConfig ccfg;
    controller = std::make_unique<control::TaskController>(ccfg);
    image::RgbImage img;
    img.resize(64, 48);
    jpeg = image::encode_jpeg(img, 80).value();
  }

  // Takes a newly arrived task unless it is the one already running.
  void poll_task() {
    if (!client->tasks().refresh()) return;
    const auto& msg = client->tasks().latest().task;
    if (bridge.is_current(msg)) return;
    auto t = bridge.set_task(msg);
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_TRUE(controller->start(*t, now.load()));
    ++tasks_started;
  }

  // One tick. With `expect_reply`, a frame is captured now and the tick waits (bounded) for its
  // detections, as if inference were instantaneous.
  control::TickOutput tick(bool expect_reply) {
    now += kTickUs;
    const std::int64_t t = now.load();
    if (expect_reply && client->submit_frame(CameraId::kEffector, t, 64, 48, jpeg)) {
      auto& box = client->detections(CameraId::kEffector);
      wait_until(
          [&] {
            box.refresh();
            return box.latest().capture_us == t;
          },
          3000);
    } else {
      client->detections(CameraId::kEffector).refresh();
    }
    poll_task();
    const auto& u = client->detections(CameraId::kEffector).latest();
    if (u.capture_us >= 0) bridge.to_detection_frame(u, in.detections);
    in.now_us = t;
    in.link_up = client->status().up;
    return controller->step(in);
  }

  std::atomic<std::int64_t>& now;
  app::TaskBridge bridge;
  std::unique_ptr<link::Client> client;
  std::unique_ptr<control::TaskController> controller;
  control::TickInput in{};
  std::vector<std::uint8_t> jpeg;
  int tasks_started = 0;
};

TEST(LinkFsm, HostKilledMidApproachHoldsWithinOneTickThenRestartResumes) {
  std::atomic<std::int64_t> clock{1'000'000};
  auto host = start_host(0);
  ASSERT_TRUE(host);
  const std::uint16_t port = host->port();
  Robot robot(port, clock);
  robot.client->start();
  ASSERT_TRUE(wait_until([&] { return robot.client->status().up; }));
  ASSERT_TRUE(wait_until([&] {
    robot.poll_task();
    return robot.tasks_started == 1;
  }));

  // Drive the task until the arm is approaching the target.
  control::TickOutput out;
  for (int i = 0; i < 500 && out.state != control::TaskState::kApproach; ++i) out = robot.tick(true);
  ASSERT_EQ(out.state, control::TaskState::kApproach) << control::to_string(out.state);
  const std::int64_t last_capture = robot.in.detections.capture_us;
  ASSERT_EQ(last_capture, clock.load());

  // Kill the host.
  host->stop();
  host.reset();
  const std::int64_t stale_after = robot.controller->fsm_config().stale_after_us;
  std::int64_t hold_at = -1;
  for (int i = 0; i < 1000 && hold_at < 0; ++i) {
    out = robot.tick(false);
    if (out.state == control::TaskState::kHold) hold_at = clock.load();
  }
  ASSERT_GE(hold_at, 0) << "never held";
  EXPECT_LE(hold_at - last_capture, stale_after + kTickUs);
  EXPECT_TRUE(out.has(control::kFlagStale) || out.has(control::kFlagLinkDown));
  EXPECT_EQ(out.resume_state, control::TaskState::kApproach);

  // In HOLD (before hold_timeout) the arm does not move.
  const control::JointVector held = out.joints;
  for (int i = 0; i < 10; ++i) {
    out = robot.tick(false);
    ASSERT_EQ(out.state, control::TaskState::kHold);
    EXPECT_TRUE(out.joints.isApprox(held)) << "moved while holding";
  }

  // The hold above came from the detection age on the test's clock, which can run ahead of the
  // client's link thread noticing the closed connection: wait for that, or "up" below could still
  // be the old session.
  ASSERT_TRUE(wait_until([&] { return !robot.client->status().up; }));

  // Restart the host on the same port: the client reconnects by itself, gets the same task
  // (not restarted), and fresh detections resume the approach.
  host = start_host(port);
  ASSERT_TRUE(host);
  ASSERT_TRUE(wait_until([&] { return robot.client->status().up; }, 10'000));
  EXPECT_EQ(robot.client->status().sessions, 2u);
  bool resumed = false;
  for (int i = 0; i < 50 && !resumed; ++i) {
    out = robot.tick(true);
    resumed = out.state != control::TaskState::kHold;
  }
  EXPECT_TRUE(resumed);
  EXPECT_EQ(out.state, control::TaskState::kApproach) << control::to_string(out.state);
  EXPECT_EQ(robot.tasks_started, 1);  // the re-sent task did not restart the arm's task
  robot.client->stop();
}

// The host stays connected (heartbeats keep the link up) but stops answering frames, e.g. a hung
// inference: only the detection age can stop the arm, and it must at the first tick past stale_after.
TEST(LinkFsm, SilentInferenceHoldsAtTheFirstTickPastStaleAfter) {
  std::atomic<std::int64_t> clock{1'000'000};
  auto gate = std::make_shared<grasp::testing::Gate>();
  auto host = start_host(0, gate);
  ASSERT_TRUE(host);
  // A miss limit far beyond the test's virtual time: the link never counts as lost here.
  Robot robot(host->port(), clock, /*heartbeat_miss_limit=*/100);
  robot.client->start();
  ASSERT_TRUE(wait_until([&] { return robot.client->status().up; }));
  ASSERT_TRUE(wait_until([&] {
    robot.poll_task();
    return robot.tasks_started == 1;
  }));
  control::TickOutput out;
  for (int i = 0; i < 500 && out.state != control::TaskState::kApproach; ++i) out = robot.tick(true);
  ASSERT_EQ(out.state, control::TaskState::kApproach);
  const std::int64_t last_capture = robot.in.detections.capture_us;
  gate->close();  // inference hangs from now on; frames still go out, no reply comes back
  const std::int64_t stale_after = robot.controller->fsm_config().stale_after_us;
  std::int64_t hold_at = -1;
  for (int i = 0; i < 1000 && hold_at < 0; ++i) {
    out = robot.tick(false);
    robot.client->submit_frame(CameraId::kEffector, clock.load(), 64, 48, robot.jpeg);
    if (out.state == control::TaskState::kHold) hold_at = clock.load();
  }
  ASSERT_GE(hold_at, 0);
  EXPECT_TRUE(robot.in.link_up);  // the link itself was fine
  EXPECT_TRUE(out.has(control::kFlagStale));
  EXPECT_GT(hold_at - last_capture, stale_after);            // not before the data was stale
  EXPECT_LE(hold_at - last_capture, stale_after + kTickUs);  // and within one tick of it
  gate->open();
  robot.client->stop();
}

TEST(LinkFsm, ArmNeverMovesWhenTheHostCannotAuthenticate) {
  std::atomic<std::int64_t> clock{1'000'000};
  host_link::ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = 0;
  cfg.psk = std::vector<std::uint8_t>(32, 0x99);  // not the robot's key
  auto rogue = host_link::Server::create(cfg, []() -> Result<std::unique_ptr<perception::Detector>> {
                 return std::unique_ptr<perception::Detector>(
                     std::make_unique<FakeDetector>(Box{0.5, 0.5, 0.05, 0.05}, nullptr));
               }).value();
  ASSERT_TRUE(rogue->start().ok());
  rogue->set_default_task(test_task());
  Robot robot(rogue->port(), clock);
  robot.client->start();
  ASSERT_TRUE(wait_until([&] { return robot.client->stats().handshake_failures >= 2; }));
  control::TickOutput first = robot.tick(true);
  control::TickOutput out = first;
  for (int i = 0; i < 50; ++i) out = robot.tick(true);
  EXPECT_EQ(out.state, control::TaskState::kIdle);
  EXPECT_EQ(robot.tasks_started, 0);
  EXPECT_TRUE(out.joints.isApprox(first.joints));
  robot.client->stop();
}

}  // namespace
}  // namespace grasp
