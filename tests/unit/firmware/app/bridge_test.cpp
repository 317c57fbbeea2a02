// TaskBridge: a TaskMsg becomes the control task (place slots through the calibration), and
// detections become observations of the task's groups.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "grasp/app/bridge.hpp"

namespace grasp::app {
namespace {

calib::ShelfCalibration affine_calibration() {
  // shelf image (u, v) -> gantry (x = 0.5 u, z = 0.8 - 0.6 v), y held at 0.55.
  Eigen::Matrix3d h;
  h << 0.5, 0.0, 0.0, 0.0, -0.6, 0.8, 0.0, 0.0, 1.0;
  calib::ShelfCalibration c;
  c.shelf_to_gantry = calib::Homography(h);
  c.fixed_m = 0.55;
  return c;
}

proto::TaskMsg task_with(std::vector<Region> regions) {
  proto::TaskMsg m;
  m.task_id = 7;
  for (std::size_t i = 0; i < regions.size(); ++i) {
    Group g;
    g.query = "query " + std::to_string(i);
    g.region = regions[i];
    m.goal.groups.push_back(g);
  }
  return m;
}

Region top_shelf() {
  Region r;
  r.name = "top shelf";
  r.boxes = {Box{0.5, 0.3, 0.4, 0.16}};
  r.bounds = Bounds{0.3, 0.7, 0.22, 0.38};
  return r;
}

Region bottom_two_shelves() {
  Region r;
  r.name = "bottom two shelves";
  r.boxes = {Box{0.5, 0.5, 0.4, 0.14}, Box{0.5, 0.7, 0.4, 0.14}};
  r.bounds = Bounds{0.3, 0.7, 0.43, 0.77};
  return r;
}

TEST(TaskBridge, EachGroupGetsPlaceSlotsSpreadOverItsRegion) {
  TaskBridge bridge(affine_calibration());
  const auto t = bridge.set_task(task_with({top_shelf(), bottom_two_shelves()}));
  ASSERT_TRUE(t) << t.error().describe();
  ASSERT_EQ(t->group_count, 2u);
  const control::GroupTask& top = t->groups[0];
  ASSERT_EQ(top.place_slot_count, 3u);
  EXPECT_NEAR(top.place_slots[0].x_m, 0.25, 1e-12);  // centre of the box first
  EXPECT_NEAR(top.place_slots[1].x_m, 0.20, 1e-12);
  EXPECT_NEAR(top.place_slots[2].x_m, 0.30, 1e-12);
  for (std::uint32_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(top.place_slots[k].z_m, 0.8 - 0.6 * 0.3, 1e-12);
    EXPECT_NEAR(top.place_slots[k].y_m, 0.55, 1e-12);
  }
  EXPECT_NEAR(top.place_target.x_m, top.place_slots[0].x_m, 1e-12);
  // Two shelves: the first two objects go to one shelf each, never the board between them.
  const control::GroupTask& bottom = t->groups[1];
  ASSERT_EQ(bottom.place_slot_count, 6u);
  EXPECT_NEAR(bottom.place_slots[0].z_m, 0.8 - 0.6 * 0.5, 1e-12);
  EXPECT_NEAR(bottom.place_slots[1].z_m, 0.8 - 0.6 * 0.7, 1e-12);
  for (std::uint32_t k = 0; k < bottom.place_slot_count; ++k) {
    EXPECT_GT(std::fabs(bottom.place_slots[k].z_m - (0.8 - 0.6 * 0.6)), 0.05) << k;
  }
  EXPECT_EQ(bridge.queries().size(), 2u);
  EXPECT_EQ(bridge.task_id(), 7u);
}

TEST(TaskBridge, RegionMappingToInfinityIsAnErrorNamingTheGroup) {
  Eigen::Matrix3d h;
  h << 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -0.5;  // u = 0.5 maps to infinity
  calib::ShelfCalibration c;
  c.shelf_to_gantry = calib::Homography(h);
  TaskBridge bridge(c);
  const proto::TaskMsg msg = task_with({top_shelf()});
  const auto t = bridge.set_task(msg);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("groups[0]"), std::string::npos) << t.error().message;
  EXPECT_FALSE(bridge.is_current(msg));  // a refused task is not taken
}

TEST(TaskBridge, EmptyGoalIsRefused) {
  TaskBridge bridge(affine_calibration());
  EXPECT_FALSE(bridge.set_task(task_with({})));
}

link::DetectionUpdate reply(CameraId camera, std::int64_t capture_us, const std::vector<std::string>& labels) {
  link::DetectionUpdate u;
  u.capture_us = capture_us;
  u.msg.camera = camera;
  u.msg.goal_similarity = 0.75;
  for (const auto& l : labels) u.msg.detections.push_back(Detection{l, Box{0.4, 0.5, 0.1, 0.2}, 0.8});
  return u;
}

TEST(TaskBridge, PublishPutsEffectorDetectionsAndShelfSimilarityInTheLoopsMailboxes) {
  TaskBridge bridge(affine_calibration());
  ASSERT_TRUE(bridge.set_task(task_with({top_shelf(), bottom_two_shelves()})));
  ControlIo io;
  bridge.publish(reply(CameraId::kEffector, 1'000, {"query 1", "not a query", "query 0"}), io);
  ASSERT_TRUE(io.detections.refresh());
  const control::DetectionFrame& f = io.detections.latest();
  EXPECT_EQ(f.capture_us, 1'000);
  ASSERT_EQ(f.count, 2u);  // the label of no group is dropped
  EXPECT_EQ(f.items[0].group, 1u);
  EXPECT_EQ(f.items[1].group, 0u);
  EXPECT_FALSE(io.similarity.refresh());  // an effector reply carries no S

  bridge.publish(reply(CameraId::kShelf, 2'000, {"query 0"}), io);
  ASSERT_TRUE(io.similarity.refresh());
  EXPECT_DOUBLE_EQ(io.similarity.latest().value, 0.75);
  EXPECT_EQ(io.similarity.latest().measured_us, 2'000);
  EXPECT_FALSE(io.detections.refresh());  // nor does a shelf reply touch the effector detections
  // S of a frame whose capture time is unknown is not given to the loop.
  bridge.publish(reply(CameraId::kShelf, -1, {}), io);
  EXPECT_FALSE(io.similarity.refresh());
}

TEST(TaskBridge, SetQueriesMapsDetectionsWithoutATaskMessage) {
  TaskBridge bridge(affine_calibration());
  const proto::TaskMsg msg = task_with({top_shelf()});
  ASSERT_TRUE(bridge.set_task(msg));
  bridge.set_queries({"pink bottle"});
  EXPECT_FALSE(bridge.is_current(msg));  // the task message is no longer what runs
  control::DetectionFrame f;
  bridge.to_detection_frame(reply(CameraId::kEffector, 5, {"query 0", "pink bottle"}), f);
  ASSERT_EQ(f.count, 1u);
  EXPECT_EQ(f.items[0].group, 0u);
}

}  // namespace
}  // namespace grasp::app
