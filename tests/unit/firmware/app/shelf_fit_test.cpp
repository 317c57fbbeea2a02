#include "grasp/app/shelf_fit.hpp"

#include <gtest/gtest.h>

namespace grasp::app {
namespace {

std::vector<calib::Correspondence> grid() {
  Eigen::Matrix3d h;
  h << 0.62, 0.05, -0.01, 0.03, -0.48, 0.55, 0.08, -0.12, 1.0;
  const calib::Homography truth(h);
  std::vector<calib::Correspondence> pts;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector2d uv(0.1 + 0.8 * i / 3.0, 0.1 + 0.8 * j / 2.0);
      pts.push_back({uv, truth.apply(uv)});
    }
  return pts;
}

ShelfFitOptions options(ShelfFitMethod m) {
  ShelfFitOptions o;
  o.method = m;
  o.fixed_m = 0.35;
  return o;
}

TEST(ShelfFit, TheDltPathIsTheCalibLibrarysFitAndFillsTheSection) {
  const auto pts = grid();
  auto fit = fit_shelf(pts, options(ShelfFitMethod::kDlt));
  ASSERT_TRUE(fit.ok()) << fit.error().describe();
  auto plain = calib::fit_homography(pts);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(fit->calibration.shelf_to_gantry.matrix(), plain->homography.matrix());
  EXPECT_EQ(fit->method, "normalized DLT (Eigen)");
  EXPECT_DOUBLE_EQ(fit->calibration.fixed_m, 0.35);
  EXPECT_EQ(fit->calibration.points, 12u);
  EXPECT_EQ(fit->calibration.fixed_axis, "gantry_y_m");
}

TEST(ShelfFit, AutoRejectsAMismarkedPointWhereOpenCvIsBuiltAndSaysWhyNotOtherwise) {
  auto pts = grid();
  pts[4].plane_m.x() += 0.06;
  auto fit = fit_shelf(pts, options(ShelfFitMethod::kAuto));
  ASSERT_TRUE(fit.ok()) << fit.error().describe();
  std::vector<std::string> labels(pts.size(), "p");
  labels[4] = "shelf-middle";
  const std::string text = describe(*fit, labels);
  if (have_opencv_calibration()) {
    EXPECT_EQ(fit->method, "RANSAC (cv::findHomography)");
    EXPECT_FALSE(fit->inlier[4]);
    EXPECT_EQ(fit->calibration.points, 11u);
    EXPECT_LT(fit->rms_mm, 0.01);
    EXPECT_NE(text.find("shelf fit: RANSAC (cv::findHomography), 11 of 12 points inliers\n"), std::string::npos)
        << text;
    EXPECT_NE(text.find("  rejected shelf-middle: "), std::string::npos) << text;
  } else {
    EXPECT_EQ(fit->method, "normalized DLT (Eigen)");
    EXPECT_NE(text.find("note: no outlier rejection: this grasp-fw was built without OpenCV's calib3d"),
              std::string::npos)
        << text;
    auto ransac = fit_shelf(pts, options(ShelfFitMethod::kRansac));
    ASSERT_FALSE(ransac.ok());
    EXPECT_EQ(ransac.error().message, std::string("RANSAC fit unavailable: ") + kNoOpenCvCalib);
  }
  EXPECT_NE(text.find("reprojection error over the inliers: rms "), std::string::npos);
}

TEST(ShelfFit, BoardsNeedArucoAndSaySoWithoutIt) {
  if (have_opencv_calibration()) GTEST_SKIP() << "this build has aruco (calib_cv_test covers the boards)";
  image::RgbImage img;
  img.resize(16, 16);
  std::string summary;
  auto r = board_points(img, calib::BoardLayout{}, summary);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, std::string("marker-board calibration unavailable: ") + kNoOpenCvCalib +
                                   "; calibrate from jogged points (--points FILE) instead");
}

}  // namespace
}  // namespace grasp::app
