// compare_detections: same label and IoU >= min_iou, greedy from the best pair, each box once.
#include <gtest/gtest.h>

#include "grasp/host_record/compare.hpp"

namespace grasp::host_record {
namespace {

Detection det(const std::string& label, double cx, double cy, double w = 0.2, double h = 0.2) {
  return {label, Box{cx, cy, w, h}, 0.8};
}

TEST(CompareDetections, MatchesSameLabelBoxesAboveTheIouAndCountsTheRest) {
  const std::vector<Detection> rec = {det("cup", 0.3, 0.3), det("ball", 0.7, 0.7), det("cup", 0.8, 0.2)};
  const std::vector<Detection> now = {det("cup", 0.31, 0.3), det("ball", 0.2, 0.8), det("block", 0.5, 0.5)};
  const auto c = compare_detections(rec, now, 0.5);
  ASSERT_EQ(c.matched.size(), 1u);
  EXPECT_EQ(c.matched[0], std::make_pair(std::size_t{0}, std::size_t{0}));
  EXPECT_EQ(c.missing, (std::vector<std::size_t>{1, 2}));
  EXPECT_EQ(c.extra, (std::vector<std::size_t>{1, 2}));
  EXPECT_FALSE(c.same());
}

TEST(CompareDetections, ADifferentLabelNeverMatchesEvenOnTheSameBox) {
  const auto c = compare_detections(std::vector{det("cup", 0.5, 0.5)}, std::vector{det("mug", 0.5, 0.5)});
  EXPECT_TRUE(c.matched.empty());
  EXPECT_EQ(c.missing.size(), 1u);
  EXPECT_EQ(c.extra.size(), 1u);
}

TEST(CompareDetections, TheBestOverlapWinsWhenTwoBoxesCompeteForOne) {
  // now[1] overlaps rec[0] better than now[0] does: it takes the match, now[0] is extra.
  const std::vector<Detection> rec = {det("cup", 0.5, 0.5)};
  const std::vector<Detection> now = {det("cup", 0.53, 0.5), det("cup", 0.5, 0.5)};
  const auto c = compare_detections(rec, now, 0.5);
  ASSERT_EQ(c.matched.size(), 1u);
  EXPECT_EQ(c.matched[0].second, 1u);
  EXPECT_EQ(c.extra, (std::vector<std::size_t>{0}));
}

TEST(CompareDetections, AnIouJustBelowTheThresholdIsNoMatch) {
  // Two 0.2-wide boxes shifted by 0.08: IoU = 0.12 / 0.28 = 0.43.
  const auto c = compare_detections(std::vector{det("cup", 0.5, 0.5, 0.2, 1.0)},
                                    std::vector{det("cup", 0.58, 0.5, 0.2, 1.0)}, 0.5);
  EXPECT_TRUE(c.matched.empty());
  const auto loose = compare_detections(std::vector{det("cup", 0.5, 0.5, 0.2, 1.0)},
                                        std::vector{det("cup", 0.58, 0.5, 0.2, 1.0)}, 0.4);
  EXPECT_EQ(loose.matched.size(), 1u);
}

TEST(ComparisonTotals, AddsFramesAndCounts) {
  ComparisonTotals t;
  t.add(compare_detections(std::vector{det("a", 0.5, 0.5)}, std::vector{det("a", 0.5, 0.5)}), 1, 1);
  t.add(compare_detections(std::vector{det("a", 0.5, 0.5)}, {}), 1, 0);
  EXPECT_EQ(t.frames, 2u);
  EXPECT_EQ(t.same_frames, 1u);
  EXPECT_EQ(t.matched, 1u);
  EXPECT_EQ(t.missing, 1u);
  EXPECT_EQ(t.extra, 0u);
}

}  // namespace
}  // namespace grasp::host_record
