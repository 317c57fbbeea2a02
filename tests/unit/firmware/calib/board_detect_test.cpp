#include "grasp/calib_cv/board_detect.hpp"

#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "grasp/calib_cv/robust_fit.hpp"

namespace grasp::calib {
namespace {

// A board of 4 x 3 markers, 80 px each, on a white 800 x 600 px sheet at 0.5 mm per px: sheet
// pixel (x, y) is gantry (x_m, z_m) = (0.05 + 0.0005 x, 0.70 - 0.0005 y). The shelf camera
// (640 x 480) sees the sheet in perspective through kSheetToCamera.
constexpr int kSheetW = 800, kSheetH = 600, kMarkerPx = 80, kCamW = 640, kCamH = 480;

Eigen::Vector2d sheet_to_plane(double x, double y) { return {0.05 + 0.0005 * x, 0.70 - 0.0005 * y}; }

cv::Matx33d sheet_to_camera() {
  // A mild perspective: the top of the sheet farther away than the bottom.
  const std::vector<cv::Point2f> sheet{{0, 0}, {kSheetW, 0}, {kSheetW, kSheetH}, {0, kSheetH}};
  const std::vector<cv::Point2f> cam{{90, 40}, {560, 60}, {600, 450}, {40, 430}};
  return cv::getPerspectiveTransform(sheet, cam);
}

struct Scene {
  image::RgbImage camera;
  BoardLayout layout;
};

Scene render_board(bool with_size) {
  cv::Mat sheet(kSheetH, kSheetW, CV_8UC3, cv::Scalar(255, 255, 255));
  Scene s;
  s.layout.dictionary = "4x4_50";
  s.layout.fixed_m = 0.35;
  s.layout.marker_size_m = with_size ? 0.0005 * kMarkerPx : 0.0;
  int id = 0;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 4; ++col, ++id) {
      const int x0 = 60 + col * 190, y0 = 60 + row * 180;
      auto m = draw_aruco_marker("4x4_50", id, kMarkerPx);
      EXPECT_TRUE(m.ok());
      const cv::Mat tile(kMarkerPx, kMarkerPx, CV_8UC3, m->pixels.data());
      tile.copyTo(sheet(cv::Rect(x0, y0, kMarkerPx, kMarkerPx)));
      s.layout.markers.push_back({id, sheet_to_plane(x0 + kMarkerPx / 2.0, y0 + kMarkerPx / 2.0)});
    }
  }
  cv::Mat cam;
  cv::warpPerspective(sheet, cam, sheet_to_camera(), cv::Size(kCamW, kCamH), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(200, 200, 200));
  s.camera.resize(kCamW, kCamH);
  std::memcpy(s.camera.pixels.data(), cam.data, s.camera.byte_size());
  return s;
}

// Where a normalized camera point is on the gantry plane, by construction.
Eigen::Vector2d truth(const Eigen::Vector2d& uv) {
  const cv::Matx33d inv = sheet_to_camera().inv();
  const cv::Vec3d p = inv * cv::Vec3d(uv.x() * kCamW, uv.y() * kCamH, 1.0);
  return sheet_to_plane(p[0] / p[2], p[1] / p[2]);
}

void expect_fit_matches_truth(const std::vector<Correspondence>& pts) {
  auto fit = fit_homography_ransac(pts, RansacOptions{.threshold_mm = 3.0});
  ASSERT_TRUE(fit.ok()) << fit.error().describe();
  EXPECT_EQ(fit->fit.points, pts.size());  // no outliers among clean detections
  EXPECT_LT(fit->fit.rms_error_m, 0.001);
  for (const Eigen::Vector2d& uv : {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(0.3, 0.7), Eigen::Vector2d(0.8, 0.3)}) {
    EXPECT_LT((fit->fit.homography.apply(uv) - truth(uv)).norm(), 0.0015) << uv.transpose();
  }
}

TEST(BoardDetect, EveryMarkerOfARenderedBoardIsFoundAndTheFitMatchesTheTruth) {
  const Scene s = render_board(false);
  auto d = detect_board(s.camera, s.layout);
  ASSERT_TRUE(d.ok()) << d.error().describe();
  EXPECT_EQ(d->found_ids.size(), 12u);
  EXPECT_TRUE(d->missing_ids.empty());
  EXPECT_TRUE(d->unknown_ids.empty());
  ASSERT_EQ(d->points.size(), 12u);  // centres only
  for (const auto& c : d->points) EXPECT_LT((truth(c.image) - c.plane_m).norm(), 0.0015);
  expect_fit_matches_truth(d->points);
}

TEST(BoardDetect, WithAMarkerSizeEachMarkerGivesItsFourCorners) {
  const Scene s = render_board(true);
  auto d = detect_board(s.camera, s.layout);
  ASSERT_TRUE(d.ok()) << d.error().describe();
  ASSERT_EQ(d->points.size(), 48u);
  for (const auto& c : d->points) EXPECT_LT((truth(c.image) - c.plane_m).norm(), 0.002);
  expect_fit_matches_truth(d->points);
}

TEST(BoardDetect, MarkersNotOnTheLayoutAreReportedAndAnEmptyViewIsAnError) {
  Scene s = render_board(false);
  s.layout.markers.erase(s.layout.markers.begin() + 2);  // id 2 is in the image, not in the layout
  s.layout.markers.push_back({40, Eigen::Vector2d(0.5, 0.5)});
  auto d = detect_board(s.camera, s.layout);
  ASSERT_TRUE(d.ok()) << d.error().describe();
  EXPECT_EQ(d->unknown_ids, std::vector<int>{2});
  EXPECT_EQ(d->missing_ids, std::vector<int>{40});

  image::RgbImage blank;
  blank.resize(kCamW, kCamH);
  std::fill(blank.pixels.begin(), blank.pixels.end(), 255);
  auto none = detect_board(blank, s.layout);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().message,
            "board detection: none of the board's 12 markers (dictionary 4x4_50) is in the image");
}

}  // namespace
}  // namespace grasp::calib
