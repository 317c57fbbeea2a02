// GroundingDINO's pre-processing against figures worked out by hand from upstream's rule
// (groundingdino/datasets/transforms.py get_size_with_aspect_ratio, gdino_image.hpp): short side
// 800 unless the long side would exceed 1333, then short = int(round(1333 * short / long)) with
// Python's half-to-even round; long = int(short * long / short), truncated.
#include "grasp/perception/gdino_image.hpp"

#include <gtest/gtest.h>

namespace grasp::perception {
namespace {

ImageSize resized(int w, int h) { return gdino_resize_size({w, h}); }

TEST(GdinoResize, FourByThreeBecomesShortSide800AndTheLongSideIsTruncated) {
  EXPECT_EQ(resized(640, 480), (ImageSize{1066, 800}));  // 800 * 640 / 480 = 1066.67 -> 1066, not 1067
  EXPECT_EQ(resized(800, 600), (ImageSize{1066, 800}));
  EXPECT_EQ(resized(480, 640), (ImageSize{800, 1066}));  // portrait: the same, transposed
}

TEST(GdinoResize, SixteenByNineIsLimitedByTheLongSide) {
  // 1920 / 1080 * 800 = 1422 > 1333: short = round(1333 * 1080 / 1920 = 749.81) = 750,
  // long = int(750 * 1920 / 1080 = 1333.33) = 1333.
  EXPECT_EQ(resized(1920, 1080), (ImageSize{1333, 750}));
  EXPECT_EQ(resized(1280, 720), (ImageSize{1333, 750}));
  EXPECT_EQ(resized(1080, 1920), (ImageSize{750, 1333}));
  // 4:1: short = round(333.25) = 333, long = int(333 * 4) = 1332.
  EXPECT_EQ(resized(4000, 1000), (ImageSize{1332, 333}));
}

TEST(GdinoResize, RoundingIsHalfToEvenAsPythonsRound) {
  // 1333 * 1001 / 2666 = 500.5 -> 500 (a half-up round would give 501); long int(1331.67) = 1331.
  EXPECT_EQ(resized(2666, 1001), (ImageSize{1331, 500}));
  // 1333 * 1003 / 2666 = 501.5 -> 502; then int(502 * 2666 / 1003 = 1334.3) = 1334: upstream's
  // own rounding can put the long side one past 1333.
  EXPECT_EQ(resized(2666, 1003), (ImageSize{1334, 502}));
}

TEST(GdinoResize, AFrameAlreadyAtTheTargetShortSideIsLeftAlone) {
  EXPECT_EQ(resized(1066, 800), (ImageSize{1066, 800}));
  EXPECT_EQ(resized(1333, 750), (ImageSize{1333, 750}));  // its target short side is 750 itself
  EXPECT_EQ(resized(800, 800), (ImageSize{800, 800}));
  EXPECT_EQ(resized(100, 50), (ImageSize{1332, 666}));  // small frames are enlarged
}

TEST(GdinoLayout, ALandscapeFrameFitsTheDefaultCanvasAtUpstreamsSize) {
  const auto l = gdino_input_layout({640, 480}, {1333, 800}).value();
  EXPECT_EQ(l.resized, (ImageSize{1066, 800}));
  EXPECT_EQ(l.canvas, (ImageSize{1333, 800}));
  EXPECT_FALSE(l.shrunk_to_fit);
  EXPECT_EQ(gdino_input_layout({1920, 1080}, {1333, 800}).value().resized, (ImageSize{1333, 750}));
}

TEST(GdinoLayout, AFrameTooLargeForTheCanvasIsShrunkKeepingItsAspect) {
  const auto l = gdino_input_layout({480, 640}, {1333, 800}).value();  // upstream 800x1066
  EXPECT_TRUE(l.shrunk_to_fit);
  EXPECT_EQ(l.resized, (ImageSize{600, 800}));  // x 800/1066
  EXPECT_FALSE(gdino_input_layout({0, 480}, {1333, 800}).ok());
}

TEST(GdinoFillInput, TheFrameSitsTopLeftNormalizedAndThePaddingIsZeroAndMasked) {
  image::RgbImage img;
  img.resize(4, 2);
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = 255;
    img.pixels[i + 1] = 0;
    img.pixels[i + 2] = 51;
  }
  // Short side 2 already: no resize; the canvas is 6x3.
  const auto l = gdino_input_layout({4, 2}, {6, 3}, 2, 6).value();
  ASSERT_EQ(l.resized, (ImageSize{4, 2}));
  GdinoImageInput in;
  ASSERT_TRUE(gdino_fill_input(img, l, in).ok());
  ASSERT_EQ(in.chw.size(), 3U * 18U);
  ASSERT_EQ(in.mask.size(), 18U);
  const float r = (1.0F - 0.485F) / 0.229F, g = (0.0F - 0.456F) / 0.224F, b = (0.2F - 0.406F) / 0.225F;
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 6; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 6 + static_cast<std::size_t>(x);
      const bool frame = x < 4 && y < 2;
      EXPECT_EQ(in.mask[i], frame ? 0 : 1) << x << "," << y;
      EXPECT_NEAR(in.chw[i], frame ? r : 0.0F, 1e-5) << x << "," << y;
      EXPECT_NEAR(in.chw[18 + i], frame ? g : 0.0F, 1e-5);
      EXPECT_NEAR(in.chw[36 + i], frame ? b : 0.0F, 1e-5);
    }
}

}  // namespace
}  // namespace grasp::perception
