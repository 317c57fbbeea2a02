// The report pictures' captions: a footer is wrapped below the picture, never cut off at its edge.
#include "grasp/render/report.hpp"

#include <gtest/gtest.h>

#include <string>

namespace grasp::render {
namespace {

GoalState one_group_goal() {
  GoalState g;
  g.instruction = "blue on top";
  g.workspace = default_workspace();
  Group blue;
  blue.query = "blue objects";
  blue.region.name = "top shelf";
  blue.region.boxes = {Box{0.5, 1.0 / 6.0, 0.9, 0.25}};
  blue.region.bounds = Bounds{0, 1, 0, 1.0 / 3.0};
  g.groups = {blue};
  return g;
}

// Pixels brighter than the black bar in the rows [y0, y1) and columns [x0, x1).
int lit_pixels(const cv::Mat& img, int y0, int y1, int x0, int x1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      if (p[0] > 40 || p[1] > 40 || p[2] > 40) ++n;
    }
  return n;
}

TEST(ShelfViewFooter, ALongFooterIsWrappedIntoABarBelowThePicture) {
  const cv::Mat shelf(480, 640, CV_8UC3, cv::Scalar(120, 120, 120));
  const std::string caption =
      "final shelf view: S=0.14, placement check failed, 3 placed by the robot (the paper's instruction)";
  const auto out = shelf_view_with_goal(shelf, one_group_goal(), {}, caption);
  ASSERT_TRUE(out.ok()) << out.error().message;
  ASSERT_EQ(out->cols, 640);
  ASSERT_GE(out->rows, 480 + 2 * 24) << "two lines or more below the picture";
  // The picture itself is untouched by the bar: its last row is the shelf's grey.
  EXPECT_EQ(lit_pixels(*out, 479, 480, 0, 640), 640);
  // Text in the bar, and none in its last 6 columns: nothing runs off the right edge.
  EXPECT_GT(lit_pixels(*out, 480, out->rows, 0, 640), 100);
  EXPECT_EQ(lit_pixels(*out, 480, out->rows, 634, 640), 0);
}

TEST(ShelfViewFooter, AShortFooterTakesOneLine) {
  const cv::Mat shelf(480, 640, CV_8UC3, cv::Scalar(120, 120, 120));
  const auto out = shelf_view_with_goal(shelf, one_group_goal(), {}, "S=0.14");
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->rows, 480 + 2 * 6 + 24);
}

TEST(KeyFrameCaption, ShowsTheTaskTimeItIsGiven) {
  EXPECT_EQ(key_frame_caption(270.44, "PLACE", "first detection"), "t=270.4s PLACE (first detection)");
}

}  // namespace
}  // namespace grasp::render
