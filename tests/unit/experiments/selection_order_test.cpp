// The detector's native order reaches the selector unsorted, so the paper's first-match
// ablation ("first") measures a different rule from highest-logit: on a frame where the first box
// in scan order is not the strongest, the two pick different objects.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "grasp/control/selection.hpp"
#include "grasp/perception/embedded_detector.hpp"

namespace grasp {
namespace {

// A grey table with two red objects: a plus-shaped one near the top (fills ~56 % of its box, so
// a lower logit) and a full square lower down (a higher logit).
image::RgbImage two_red_objects() {
  image::RgbImage img;
  img.width = 640;
  img.height = 480;
  img.pixels.assign(std::size_t{640} * 480 * 3, 150);
  auto paint = [&](int x0, int y0, int w, int h) {
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) {
        std::uint8_t* p = img.pixels.data() + (static_cast<std::size_t>(y) * 640 + static_cast<std::size_t>(x)) * 3;
        p[0] = 200;
        p[1] = 30;
        p[2] = 30;
      }
  };
  paint(460, 60, 60, 20);  // the plus: a horizontal bar...
  paint(480, 40, 20, 60);  // ...and a vertical one
  paint(80, 300, 90, 90);  // the square
  return img;
}

std::vector<Detection> detect(const image::RgbImage& img) {
  perception::EmbeddedDetectorConfig cfg;
  cfg.on_warning = [](std::string_view) {};
  cfg.on_note = [](std::string_view) {};
  cfg.on_repeat_note = [](std::string_view) {};
  cfg.note_once = std::make_shared<perception::NoteOnce>();
  auto det = perception::EmbeddedDetector::create(cfg).value();
  const std::vector<std::string> q = {"red things"};
  return det->detect(img, q).value();
}

control::DetectionFrame to_frame(const std::vector<Detection>& dets) {
  control::DetectionFrame f;
  f.capture_us = 0;
  for (const auto& d : dets) f.push(control::Observation{0, d.box, d.logit});
  return f;
}

std::uint32_t pick(control::SelectionStrategy s, const control::DetectionFrame& f) {
  control::SelectionConfig c;
  c.strategy = s;
  c.lock_enabled = false;
  control::TargetSelector sel(c);
  const auto chosen = sel.select(f, ~control::GroupMask{0});
  EXPECT_TRUE(chosen.has_value());
  return chosen ? chosen->index : 99;
}

TEST(SelectionOnDetectorOrder, FirstMatchAndHighestLogitPickDifferentObjectsWhenTheFirstBoxIsWeaker) {
  const auto dets = detect(two_red_objects());
  ASSERT_EQ(dets.size(), 2U);
  ASSERT_LT(dets[0].box.cy, dets[1].box.cy) << "scan order: the upper object first";
  ASSERT_LT(dets[0].logit, dets[1].logit) << "the upper object is the weaker match";
  const auto f = to_frame(dets);
  EXPECT_EQ(pick(control::SelectionStrategy::kFirst, f), 0U);
  EXPECT_EQ(pick(control::SelectionStrategy::kHighestLogit, f), 1U);
}

TEST(SelectionOnDetectorOrder, FirstMatchAndHighestLogitAgreeWhenTheFirstBoxIsStrongest) {
  auto img = two_red_objects();
  // Mirror the frame top to bottom: the square comes first in the scan now.
  image::RgbImage flipped = img;
  const std::size_t row = std::size_t{640} * 3;
  for (std::size_t y = 0; y < 480; ++y)
    std::copy_n(img.pixels.data() + (479 - y) * row, row, flipped.pixels.data() + y * row);
  const auto dets = detect(flipped);
  ASSERT_EQ(dets.size(), 2U);
  ASSERT_GT(dets[0].logit, dets[1].logit);
  const auto f = to_frame(dets);
  EXPECT_EQ(pick(control::SelectionStrategy::kFirst, f), pick(control::SelectionStrategy::kHighestLogit, f));
}

}  // namespace
}  // namespace grasp
