#include "grasp/calib_cv/robust_fit.hpp"

#include <vector>

#include <gtest/gtest.h>

namespace grasp::calib {
namespace {

// The same plausible perspective shelf camera as homography_test.cpp.
Eigen::Matrix3d true_h() {
  Eigen::Matrix3d h;
  h << 0.62, 0.05, -0.01, 0.03, -0.48, 0.55, 0.08, -0.12, 1.0;
  return h;
}

std::vector<Correspondence> grid(int nx, int ny) {
  const Homography truth(true_h());
  std::vector<Correspondence> pts;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector2d uv(0.1 + 0.8 * i / (nx - 1), 0.1 + 0.8 * j / (ny - 1));
      pts.push_back({uv, truth.apply(uv)});
    }
  return pts;
}

TEST(RansacFit, ExactPointsGiveTheTrueHomographyAndAllInliers) {
  const auto pts = grid(4, 3);
  auto r = fit_homography_ransac(pts);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->fit.points, 12u);
  EXPECT_LT(r->fit.max_error_m, 1e-6);
  for (bool in : r->inlier) EXPECT_TRUE(in);
  const Homography truth(true_h());
  const Eigen::Vector2d probe(0.47, 0.61);
  EXPECT_LT((r->fit.homography.apply(probe) - truth.apply(probe)).norm(), 1e-6);
}

TEST(RansacFit, AMismarkedPointIsRejectedWhereTheDltBends) {
  auto pts = grid(4, 4);
  pts[5].plane_m += Eigen::Vector2d(0.08, -0.05);  // 9 cm off: a point marked on the wrong marker
  auto plain = fit_homography(pts);
  ASSERT_TRUE(plain.ok());
  EXPECT_GT(plain->max_error_m, 0.02);  // every point pays for the bad one

  auto r = fit_homography_ransac(pts, RansacOptions{.threshold_mm = 5.0});
  ASSERT_TRUE(r.ok()) << r.error().describe();
  for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(r->inlier[i], i != 5) << i;
  EXPECT_EQ(r->fit.points, 15u);
  EXPECT_LT(r->fit.rms_error_m, 1e-6);
  EXPECT_GT(r->error_mm[5], 90.0);
}

TEST(RansacFit, DegenerateAndShortSetsKeepThePlainFitsWording) {
  auto few = grid(2, 2);
  few.pop_back();
  auto r = fit_homography_ransac(few);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "homography fit needs at least 4 correspondences, got 3");
  std::vector<Correspondence> line;
  line.reserve(5);
  for (int i = 0; i < 5; ++i) line.push_back({Eigen::Vector2d(0.1 * i, 0.2 * i), Eigen::Vector2d(0.1 * i, 0.3)});
  auto d = fit_homography_ransac(line);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().message, "degenerate correspondences: the image points are collinear or coincide");
}

}  // namespace
}  // namespace grasp::calib
