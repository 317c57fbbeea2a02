#include "grasp/perception/similarity.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace grasp::perception {
namespace {

constexpr double kEps = 1e-9;

TEST(Similarity, IouOfIdenticalBoxesIsOneAndOfDisjointBoxesZero) {
  const Box a{0.5, 0.5, 0.2, 0.2};
  EXPECT_NEAR(iou(a, a), 1.0, kEps);
  EXPECT_NEAR(iou(a, Box{0.9, 0.9, 0.1, 0.1}), 0.0, kEps);
  // Half-overlapping in x: inter 0.1*0.2 = 0.02, union 0.06.
  EXPECT_NEAR(iou(a, Box{0.6, 0.5, 0.2, 0.2}), 1.0 / 3.0, kEps);
}

TEST(Similarity, RawScoreIsIouPlusOneMinusCentreDistance) {
  EXPECT_NEAR(raw_similarity(Box{0.5, 0.5, 0.2, 0.2}, Box{0.5, 0.5, 0.2, 0.2}), 2.0, kEps);
  EXPECT_NEAR(raw_similarity(Box{0.5, 0.5, 0.2, 0.2}, Box{0.6, 0.5, 0.2, 0.2}), 1.0 / 3.0 + 0.9, kEps);
  // 3-4-5 triangle, no overlap: r = 0 + (1 - 0.5).
  EXPECT_NEAR(raw_similarity(Box{0.1, 0.1, 0.05, 0.05}, Box{0.4, 0.5, 0.05, 0.05}), 0.5, kEps);
}

TEST(Similarity, NoGoalBoxesScoresZero) {
  const std::vector<LabeledBox> goal;
  const std::vector<LabeledBox> dets = {{"a", {0.5, 0.5, 0.1, 0.1}}};
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets));
  EXPECT_EQ(r.score, 0.0);
  EXPECT_TRUE(r.per_goal.empty());
}

TEST(Similarity, ExactMatchScoresOne) {
  const std::vector<LabeledBox> goal = {{"blue objects", {0.5, 0.2, 0.3, 0.2}}};
  const std::vector<LabeledBox> dets = {{"blue objects", {0.5, 0.2, 0.3, 0.2}}};
  EXPECT_NEAR(goal_similarity(goal, std::span<const LabeledBox>(dets)).score, 1.0, kEps);
}

TEST(Similarity, OnlyLabelMatchedDetectionsCount) {
  const std::vector<LabeledBox> goal = {{"blue objects", {0.5, 0.2, 0.3, 0.2}}};
  const std::vector<LabeledBox> dets = {{"metal things", {0.5, 0.2, 0.3, 0.2}}};
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets));
  EXPECT_EQ(r.score, 0.0);
  EXPECT_TRUE(std::isinf(r.raw_best[0]));
}

TEST(Similarity, BestDetectionPerGoalBoxIsUsed) {
  const std::vector<LabeledBox> goal = {{"a", {0.5, 0.5, 0.2, 0.2}}};
  const std::vector<LabeledBox> dets = {{"a", {0.9, 0.9, 0.1, 0.1}}, {"a", {0.6, 0.5, 0.2, 0.2}}};
  SimilarityConfig cfg;
  cfg.tau = 0.0;
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets), cfg);
  EXPECT_NEAR(r.raw_best[0], 1.0 / 3.0 + 0.9, kEps);
  EXPECT_NEAR(r.score, (1.0 / 3.0 + 0.9) / 2.0, kEps);
}

// Two goals: g1 matched at r1 = 1/3 + 0.9, g2 at r2 = 0 + (1 - 0.2) = 0.8 (touching boxes).
class TwoGoals : public ::testing::Test {
 protected:
  std::vector<LabeledBox> goal = {{"a", {0.2, 0.2, 0.2, 0.2}}, {"b", {0.7, 0.7, 0.2, 0.2}}};
  std::vector<LabeledBox> dets = {{"a", {0.3, 0.2, 0.2, 0.2}}, {"b", {0.7, 0.9, 0.2, 0.2}}};
  const double r1 = 1.0 / 3.0 + 0.9;
  const double r2 = 0.8;
};

TEST_F(TwoGoals, DivideByTwoAveragesOverGoalBoxes) {
  SimilarityConfig cfg;
  cfg.tau = 0.0;
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets), cfg);
  ASSERT_EQ(r.per_goal.size(), 2U);
  EXPECT_NEAR(r.per_goal[0], r1 / 2, kEps);
  EXPECT_NEAR(r.per_goal[1], r2 / 2, kEps);
  EXPECT_NEAR(r.score, (r1 / 2 + r2 / 2) / 2, kEps);
}

TEST_F(TwoGoals, TauZeroesScoresBelowIt) {
  SimilarityConfig cfg;
  cfg.tau = 0.5;  // s2 = 0.4 < 0.5
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets), cfg);
  EXPECT_NEAR(r.per_goal[0], r1 / 2, kEps);
  EXPECT_EQ(r.per_goal[1], 0.0);
  EXPECT_NEAR(r.score, r1 / 4, kEps);
}

TEST_F(TwoGoals, MaxOverMatchedPairsMakesTheBestGoalScoreOne) {
  SimilarityConfig cfg;
  cfg.tau = 0.0;
  cfg.normalization = Normalization::kMaxOverMatchedPairs;
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets), cfg);
  EXPECT_NEAR(r.per_goal[0], 1.0, kEps);
  EXPECT_NEAR(r.per_goal[1], r2 / r1, kEps);
  EXPECT_NEAR(r.score, (1.0 + r2 / r1) / 2, kEps);
}

TEST(Similarity, PixelCoordinatesAreRescaledByGlobalMaxima) {
  // Corners: goal x 90..110, det x 110..130; y 90..110 for both. Max x = 130, max y = 110.
  const std::vector<LabeledBox> goal = {{"a", {100, 100, 20, 20}}};
  const std::vector<LabeledBox> dets = {{"a", {120, 100, 20, 20}}};
  SimilarityConfig cfg;
  cfg.tau = 0.0;
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets), cfg);
  // After scaling the boxes touch (IoU 0) and the centres are 20/130 apart in x.
  EXPECT_NEAR(r.raw_best[0], 1.0 - 20.0 / 130.0, kEps);
  EXPECT_NEAR(r.score, (1.0 - 20.0 / 130.0) / 2, kEps);
}

TEST(Similarity, NormalizedCoordinatesAreNotRescaled) {
  // A corner exactly at 1 does not trigger rescaling.
  const std::vector<LabeledBox> goal = {{"a", {0.9, 0.5, 0.2, 0.2}}};
  const std::vector<LabeledBox> dets = {{"a", {0.8, 0.5, 0.2, 0.2}}};
  SimilarityConfig cfg;
  cfg.tau = 0.0;
  const auto r = goal_similarity(goal, std::span<const LabeledBox>(dets), cfg);
  EXPECT_NEAR(r.raw_best[0], 1.0 / 3.0 + 0.9, kEps);
}

TEST(Similarity, GoalBoxesComeFromEveryRegionBoxOfEveryGroup) {
  GoalState g;
  g.groups.resize(2);
  g.groups[0].query = "blue objects";
  g.groups[0].region.boxes = {{0.5, 0.15, 0.9, 0.3}};
  g.groups[1].query = "metal things";
  g.groups[1].region.boxes = {{0.25, 0.8, 0.4, 0.3}, {0.75, 0.8, 0.4, 0.3}};
  const auto boxes = goal_boxes(g);
  ASSERT_EQ(boxes.size(), 3U);
  EXPECT_EQ(boxes[0].label, "blue objects");
  EXPECT_EQ(boxes[2].label, "metal things");
  EXPECT_EQ(boxes[2].box, (Box{0.75, 0.8, 0.4, 0.3}));
}

TEST(Placement, DetectionOutsideItsGroupRegionIsAViolation) {
  GoalState g;
  g.groups.resize(2);
  g.groups[0].query = "blue objects";
  g.groups[0].region.bounds = Bounds{0.0, 1.0, 0.0, 0.33};
  g.groups[1].query = "metal things";
  g.groups[1].region.bounds = Bounds{0.0, 1.0, 0.66, 1.0};
  const std::vector<Detection> dets = {{"blue objects", {0.4, 0.2, 0.1, 0.1}, 0.9},
                                       {"blue objects", {0.6, 0.5, 0.1, 0.1}, 0.8},
                                       {"red things", {0.6, 0.5, 0.1, 0.1}, 0.8}};
  const auto rep = check_placement(g, dets);
  EXPECT_FALSE(rep.all_placed);
  EXPECT_EQ(rep.checked, 2U);
  ASSERT_EQ(rep.violations.size(), 1U);
  EXPECT_EQ(rep.violations[0].group_index, 0U);
  EXPECT_EQ(rep.violations[0].detection_index, 1U);
  ASSERT_EQ(rep.groups_without_detections.size(), 1U);
  EXPECT_EQ(rep.groups_without_detections[0], 1U);
}

TEST(Placement, AllCentresInsideTheirBoundsPass) {
  GoalState g;
  g.groups.resize(1);
  g.groups[0].query = "blue objects";
  g.groups[0].region.bounds = Bounds{0.0, 0.5, 0.0, 0.33};
  const std::vector<Detection> dets = {{"blue objects", {0.45, 0.30, 0.3, 0.3}, 0.9}};
  const auto rep = check_placement(g, dets);
  EXPECT_TRUE(rep.all_placed);
  EXPECT_EQ(rep.checked, 1U);
}

}  // namespace
}  // namespace grasp::perception
