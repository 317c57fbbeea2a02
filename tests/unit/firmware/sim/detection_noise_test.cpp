#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "grasp/sim/detection_noise.hpp"

namespace grasp::sim {
namespace {

std::vector<Detection> one_box(double logit = 0.8) {
  return {Detection{"brown block", Box{0.5, 0.5, 0.2, 0.2}, logit}};
}

TEST(DetectionNoise, NoneLeavesDetectionsUnchanged) {
  DetectionNoise n(DetectionNoiseParams::none(), 1);
  const std::vector<std::string> queries = {"brown block"};
  for (int i = 0; i < 100; ++i) {
    auto d = one_box();
    n.apply(d, queries);
    ASSERT_EQ(d, one_box());
  }
}

TEST(DetectionNoise, MissRateDropsThatFractionOfLargeBoxes) {
  DetectionNoiseParams p;
  p.miss_rate = 0.3;
  DetectionNoise n(p, 2);
  int kept = 0;
  for (int i = 0; i < 4000; ++i) {
    auto d = one_box();
    n.apply(d, {});
    kept += static_cast<int>(d.size());
  }
  EXPECT_NEAR(kept / 4000.0, 0.7, 0.03);
}

TEST(DetectionNoise, SmallBoxesAreMissedMoreOften) {
  DetectionNoiseParams p;
  p.miss_rate = 0.1;
  p.small_box_miss_gain = 2.0;
  DetectionNoise n(p, 3);
  int kept_small = 0, kept_large = 0;
  for (int i = 0; i < 4000; ++i) {
    std::vector<Detection> small = {Detection{"x", Box{0.5, 0.5, 0.02, 0.02}, 0.8}};
    auto large = one_box();
    n.apply(small, {});
    n.apply(large, {});
    kept_small += static_cast<int>(small.size());
    kept_large += static_cast<int>(large.size());
  }
  // Small (area 4e-4): p = 0.1 * (1 + 2 * 0.96) = 0.292; large: 0.1.
  EXPECT_NEAR(kept_small / 4000.0, 1.0 - 0.1 * (1 + 2 * 0.96), 0.03);
  EXPECT_NEAR(kept_large / 4000.0, 0.9, 0.03);
}

TEST(DetectionNoise, LogitNoiseBelowThresholdRemovesTheBox) {
  DetectionNoiseParams p;
  p.logit_sigma = 0.1;
  DetectionNoise n(p, 4);
  int kept = 0;
  for (int i = 0; i < 4000; ++i) {
    auto d = one_box(0.35);  // exactly at the threshold: about half fall below
    n.apply(d, {});
    kept += static_cast<int>(d.size());
    for (const auto& x : d) EXPECT_GE(x.logit, p.box_threshold);
  }
  EXPECT_NEAR(kept / 4000.0, 0.5, 0.04);
}

TEST(DetectionNoise, FalsePositivesCarryQueryLabelsAndPlausibleLogits) {
  DetectionNoiseParams p;
  p.false_positive_rate = 2.0;
  DetectionNoise n(p, 5);
  const std::vector<std::string> queries = {"blue objects", "metal things"};
  std::size_t total = 0;
  for (int i = 0; i < 1000; ++i) {
    std::vector<Detection> d;
    n.apply(d, queries);
    total += d.size();
    for (const auto& x : d) {
      EXPECT_TRUE(x.label == queries[0] || x.label == queries[1]);
      EXPECT_GE(x.logit, p.box_threshold);
      EXPECT_LE(x.logit, p.fp_logit_max);
      EXPECT_GE(x.box.x_min(), -1e-12);
      EXPECT_LE(x.box.x_max(), 1.0 + 1e-12);
    }
  }
  EXPECT_NEAR(total / 1000.0, 2.0, 0.15);
}

TEST(DetectionNoise, JitterKeepsBoxesInsideTheImage) {
  DetectionNoiseParams p;
  p.box_jitter = 0.5;
  DetectionNoise n(p, 6);
  for (int i = 0; i < 1000; ++i) {
    std::vector<Detection> d = {Detection{"x", Box{0.95, 0.05, 0.1, 0.1}, 0.9}};
    n.apply(d, {});
    for (const auto& x : d) {
      EXPECT_GE(x.box.x_min(), -1e-12);
      EXPECT_LE(x.box.x_max(), 1.0 + 1e-12);
      EXPECT_GE(x.box.y_min(), -1e-12);
      EXPECT_GT(x.box.w, 0.0);
    }
  }
}

TEST(DetectionNoise, LevelDefaultsAreValidAndGetWorse) {
  const auto e = DetectionNoiseParams::for_level(Level::kEasy);
  const auto m = DetectionNoiseParams::for_level(Level::kMedium);
  const auto h = DetectionNoiseParams::for_level(Level::kHard);
  for (const auto* p : {&e, &m, &h}) EXPECT_TRUE(p->validate().ok());
  EXPECT_LT(e.miss_rate, m.miss_rate);
  EXPECT_LT(m.miss_rate, h.miss_rate);
  EXPECT_LT(e.false_positive_rate, h.false_positive_rate);
  EXPECT_LT(e.logit_sigma, h.logit_sigma);
}

TEST(DetectionNoise, ValidateNamesTheKey) {
  DetectionNoiseParams p;
  p.miss_rate = 1.5;
  auto s = p.validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("miss_rate"), std::string::npos);
}

TEST(DetectionNoise, SameSeedSameErrors) {
  const auto p = DetectionNoiseParams::for_level(Level::kHard);
  DetectionNoise a(p, 77), b(p, 77);
  const std::vector<std::string> q = {"brown block"};
  for (int i = 0; i < 200; ++i) {
    auto da = one_box(), db = one_box();
    a.apply(da, q);
    b.apply(db, q);
    ASSERT_EQ(da, db);
  }
}

}  // namespace
}  // namespace grasp::sim
