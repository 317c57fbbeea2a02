#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "grasp/render/render.hpp"

namespace grasp::render {
namespace {

GoalState two_group_goal() {
  GoalState g;
  g.instruction = "blue on top, metal on the bottom two";
  g.workspace = default_workspace();
  Group blue;
  blue.query = "blue objects";
  blue.region.name = "top shelf";
  blue.region.boxes = {Box{0.5, 1.0 / 6.0, 0.9, 0.25}};
  blue.region.bounds = Bounds{0, 1, 0, 1.0 / 3.0};
  Group metal;
  metal.query = "metal things";
  metal.region.name = "bottom two shelves, left";
  metal.region.boxes = {Box{0.2, 0.5, 0.3, 0.25}, Box{0.2, 5.0 / 6.0, 0.3, 0.25}};
  metal.region.bounds = Bounds{0, 0.4, 1.0 / 3.0, 1};
  g.groups = {blue, metal};
  return g;
}

cv::Vec3b at(const cv::Mat& img, double x, double y) {
  return img.at<cv::Vec3b>(static_cast<int>(y * img.rows), static_cast<int>(x * img.cols));
}

cv::Vec3b bgr(const cv::Scalar& s) {
  return cv::Vec3b(static_cast<uchar>(s[0]), static_cast<uchar>(s[1]), static_cast<uchar>(s[2]));
}

// Decodes the PNG bytes the way a viewer would.
cv::Mat decode(const std::vector<std::uint8_t>& png) { return cv::imdecode(png, cv::IMREAD_COLOR); }

TEST(RenderGoal, RegionPixelsHaveTheGroupColourAndOthersDoNot) {
  GoalPictureOptions o;
  o.fill_alpha = 1.0;  // exact colours
  o.draw_labels = false;
  o.draw_grid = false;
  auto img = render_goal(two_group_goal(), o);
  ASSERT_TRUE(img.ok());
  auto png = encode_png(*img);
  ASSERT_TRUE(png.ok());
  const cv::Mat d = decode(*png);
  ASSERT_EQ(d.cols, o.width);
  ASSERT_EQ(d.rows, o.height);
  const cv::Vec3b blue = bgr(group_colour(0));
  const cv::Vec3b metal = bgr(group_colour(1));
  const cv::Vec3b canvas = bgr(o.canvas_colour);
  EXPECT_EQ(at(d, 0.5, 1.0 / 6.0), blue);
  EXPECT_EQ(at(d, 0.9, 0.2), blue);
  EXPECT_EQ(at(d, 0.2, 0.5), metal);
  EXPECT_EQ(at(d, 0.2, 0.83), metal);
  // Outside every region: the right side of the bottom shelves, the gap between shelves.
  EXPECT_EQ(at(d, 0.8, 0.5), canvas);
  EXPECT_EQ(at(d, 0.8, 0.9), canvas);
  EXPECT_NE(at(d, 0.5, 0.66), blue);
  EXPECT_NE(at(d, 0.5, 0.66), metal);
}

TEST(RenderGoal, BlendsTheFillOverTheCanvas) {
  GoalPictureOptions o;
  o.draw_labels = false;
  o.draw_grid = false;
  auto img = render_goal(two_group_goal(), o);
  ASSERT_TRUE(img.ok());
  const cv::Vec3b px = at(*img, 0.5, 1.0 / 6.0);
  const cv::Scalar c = group_colour(0);
  for (int ch = 0; ch < 3; ++ch) {
    const double want = o.fill_alpha * c[ch] + (1.0 - o.fill_alpha) * o.canvas_colour[ch];
    EXPECT_NEAR(px[ch], want, 1.5) << "channel " << ch;
  }
}

TEST(RenderGoal, LabelsAndGridChangePixels) {
  GoalPictureOptions plain;
  plain.draw_labels = false;
  plain.draw_grid = false;
  GoalPictureOptions full;
  auto a = render_goal(two_group_goal(), plain);
  auto b = render_goal(two_group_goal(), full);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  cv::Mat diff;
  cv::absdiff(*a, *b, diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1)), 100);
}

TEST(RenderGoal, DrawsOverBackgroundKeepingItsSize) {
  cv::Mat photo(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  GoalPictureOptions o;
  o.background = &photo;
  o.fill_alpha = 1.0;
  o.draw_labels = false;
  o.draw_grid = false;
  auto img = render_goal(two_group_goal(), o);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->cols, 640);
  EXPECT_EQ(img->rows, 480);
  EXPECT_EQ(at(*img, 0.5, 1.0 / 6.0), bgr(group_colour(0)));
  EXPECT_EQ(at(*img, 0.8, 0.5), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(photo.at<cv::Vec3b>(80, 320), cv::Vec3b(10, 20, 30)) << "background must not be modified";
}

TEST(RenderGoal, AcceptsGreyBackground) {
  cv::Mat grey(100, 200, CV_8UC1, cv::Scalar(128));
  GoalPictureOptions o;
  o.background = &grey;
  auto img = render_goal(two_group_goal(), o);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->channels(), 3);
}

TEST(RenderGoal, RejectsAbsurdCanvasSize) {
  GoalPictureOptions o;
  o.width = 100000;
  auto img = render_goal(two_group_goal(), o);
  ASSERT_FALSE(img.ok());
  EXPECT_NE(img.error().message.find("[16,8192]"), std::string::npos);
}

TEST(DrawBoxes, OutlinesBoxesInTheirColourAndLeavesInsideAlone) {
  cv::Mat img(200, 200, CV_8UC3, cv::Scalar(0, 0, 0));
  const LabeledBox boxes[] = {{Box{0.5, 0.5, 0.5, 0.5}, "", cv::Scalar(0, 255, 0), -1.0}};
  draw_boxes(img, boxes, 2);
  EXPECT_EQ(img.at<cv::Vec3b>(100, 50), cv::Vec3b(0, 255, 0));  // left edge at x = 0.25
  EXPECT_EQ(img.at<cv::Vec3b>(100, 100), cv::Vec3b(0, 0, 0));
}

TEST(DrawBoxes, ClipsBoxesOutsideTheImage) {
  cv::Mat img(50, 50, CV_8UC3, cv::Scalar(0, 0, 0));
  const LabeledBox boxes[] = {{Box{0.95, 0.95, 0.5, 0.5}, "cup", cv::Scalar(255, 0, 0), 0.87}};
  draw_boxes(img, boxes);
  EXPECT_GT(cv::countNonZero(img.reshape(1)), 0);
}

TEST(WritePng, ReportsUnwritablePath) {
  cv::Mat img(10, 10, CV_8UC3, cv::Scalar(1, 2, 3));
  auto st = write_png(img, "/nonexistent-dir/x.png");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("/nonexistent-dir/x.png"), std::string::npos);
}

TEST(ReadImage, ReportsMissingFile) {
  auto img = read_image("/nonexistent-dir/shelf.jpg");
  ASSERT_FALSE(img.ok());
  EXPECT_EQ(img.error().code, ErrorCode::kNotFound);
}

}  // namespace
}  // namespace grasp::render
