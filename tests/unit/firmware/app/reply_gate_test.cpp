#include "grasp/app/reply_gate.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace grasp::app {
namespace {

struct Delivered {
  CameraId cam;
  std::int64_t capture_us;
  int value;
};

std::vector<Delivered> deliver(ReplyGate<int>& g, std::int64_t t) {
  std::vector<Delivered> out;
  g.deliver_due(t, [&](CameraId c, std::int64_t cap, int& v) { out.push_back({c, cap, v}); });
  return out;
}

TEST(ReplyGate, AReplyIsDeliveredExactlyLatencyAfterItsCaptureNeverEarlier) {
  ReplyGate<int> g(100'000);
  ASSERT_TRUE(g.on_capture(CameraId::kEffector, 1'000'000));
  ASSERT_TRUE(g.on_reply(CameraId::kEffector, 1'000'000, 7));  // arrived "instantly" over loopback
  EXPECT_TRUE(deliver(g, 1'080'000).empty());                  // before capture + latency
  const auto d = deliver(g, 1'100'000);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].capture_us, 1'000'000);
  EXPECT_EQ(d[0].value, 7);
  EXPECT_FALSE(g.in_flight(CameraId::kEffector));
}

TEST(ReplyGate, TimeMustWaitAtTheDeliveryInstantWhileTheReplyIsMissing) {
  ReplyGate<int> g(100'000);
  g.on_capture(CameraId::kEffector, 0);
  EXPECT_FALSE(g.must_wait(99'999));  // time may run up to the delivery instant
  EXPECT_TRUE(g.must_wait(100'000));
  g.on_reply(CameraId::kEffector, 0, 1);
  EXPECT_FALSE(g.must_wait(100'000));
}

TEST(ReplyGate, OneFrameInFlightPerCameraAndTheCamerasAreIndependent) {
  ReplyGate<int> g(50'000);
  EXPECT_TRUE(g.on_capture(CameraId::kEffector, 10));
  EXPECT_FALSE(g.on_capture(CameraId::kEffector, 20));  // still waiting for 10
  EXPECT_TRUE(g.on_capture(CameraId::kShelf, 20));
  EXPECT_TRUE(g.on_reply(CameraId::kShelf, 20, 2));
  EXPECT_TRUE(g.must_wait(60'000));  // the effector reply is still missing
  g.on_reply(CameraId::kEffector, 10, 1);
  const auto d = deliver(g, 70'000);
  ASSERT_EQ(d.size(), 2u);
}

TEST(ReplyGate, RepliesToOtherFramesAreRefused) {
  ReplyGate<int> g(0);
  EXPECT_FALSE(g.on_reply(CameraId::kEffector, 5, 1));  // nothing in flight
  g.on_capture(CameraId::kEffector, 5);
  EXPECT_FALSE(g.on_reply(CameraId::kEffector, 6, 1));  // another frame's
  EXPECT_FALSE(g.on_reply(CameraId::kShelf, 5, 1));     // another camera's
  EXPECT_TRUE(g.on_reply(CameraId::kEffector, 5, 1));
  EXPECT_FALSE(g.on_reply(CameraId::kEffector, 5, 2));  // a duplicate
}

TEST(ReplyGate, AnAbandonedFrameFreesItsCameraAndALateReplyIsIgnored) {
  ReplyGate<int> g(100);
  g.on_capture(CameraId::kEffector, 0);
  EXPECT_EQ(g.abandon_overdue(50), 0);  // not due yet
  EXPECT_EQ(g.abandon_overdue(100), 1);
  EXPECT_EQ(g.abandoned(), 1u);
  EXPECT_FALSE(g.must_wait(1'000));
  EXPECT_FALSE(g.on_reply(CameraId::kEffector, 0, 1));
  EXPECT_TRUE(g.on_capture(CameraId::kEffector, 200));
}

TEST(ReplyGate, ACancelledSendLeavesNothingInFlight) {
  ReplyGate<int> g(100);
  g.on_capture(CameraId::kShelf, 0);
  g.cancel(CameraId::kShelf);
  EXPECT_FALSE(g.in_flight(CameraId::kShelf));
  EXPECT_FALSE(g.must_wait(1'000));
}

}  // namespace
}  // namespace grasp::app
