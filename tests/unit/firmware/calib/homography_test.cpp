#include "grasp/calib/homography.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace grasp::calib {
namespace {

// A plausible shelf camera: perspective (non-affine) image -> gantry x/z plane, metres.
Eigen::Matrix3d true_h() {
  Eigen::Matrix3d h;
  h << 0.62, 0.05, -0.01, 0.03, -0.48, 0.55, 0.08, -0.12, 1.0;
  return h;
}

std::vector<Correspondence> grid_points(const Eigen::Matrix3d& h, int nx, int ny) {
  const Homography truth(h);
  std::vector<Correspondence> pts;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector2d uv(0.1 + 0.8 * i / (nx - 1), 0.1 + 0.8 * j / (ny - 1));
      pts.push_back({uv, truth.apply(uv)});
    }
  }
  return pts;
}

TEST(Homography, FitIsExactOnFourSyntheticPoints) {
  const auto pts = grid_points(true_h(), 2, 2);
  auto fit = fit_homography(pts);
  ASSERT_TRUE(fit.ok()) << fit.error().describe();
  EXPECT_LT(fit->rms_error_m, 1e-10);
  const Homography truth(true_h());
  // Exact everywhere, not only at the fitted points.
  for (const Eigen::Vector2d& uv :
       {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(0.05, 0.93), Eigen::Vector2d(0.7, 0.2)}) {
    EXPECT_NEAR((fit->homography.apply(uv) - truth.apply(uv)).norm(), 0.0, 1e-9);
  }
  EXPECT_NEAR((fit->homography.matrix() - truth.matrix()).norm(), 0.0, 1e-8);
}

TEST(Homography, FitIsExactOnManyPointsAndInverseRoundTrips) {
  const auto pts = grid_points(true_h(), 4, 3);
  auto fit = fit_homography(pts);
  ASSERT_TRUE(fit.ok()) << fit.error().describe();
  EXPECT_LT(fit->max_error_m, 1e-10);
  EXPECT_EQ(fit->points, 12u);
  for (const auto& c : pts) {
    EXPECT_NEAR((fit->homography.apply_inverse(c.plane_m) - c.image).norm(), 0.0, 1e-9);
  }
}

TEST(Homography, FitIsRobustToNoise) {
  auto pts = grid_points(true_h(), 5, 4);
  // Deterministic pseudo-noise of +-1 mm in the plane and +-0.002 in the image.
  unsigned s = 12345;
  auto noise = [&s](double amp) {
    s = s * 1103515245u + 12345u;
    return amp * (static_cast<double>((s >> 8) & 0xFFFF) / 65535.0 * 2.0 - 1.0);
  };
  for (auto& c : pts) {
    c.plane_m += Eigen::Vector2d(noise(0.001), noise(0.001));
    c.image += Eigen::Vector2d(noise(0.002), noise(0.002));
  }
  auto fit = fit_homography(pts);
  ASSERT_TRUE(fit.ok()) << fit.error().describe();
  // Residual at the data is of the order of the noise, and the model error away from the
  // data stays of the same order: least squares averages the noise out instead of amplifying it.
  EXPECT_LT(fit->rms_error_m, 0.003);
  EXPECT_GT(fit->rms_error_m, 0.0);
  const Homography truth(true_h());
  for (const Eigen::Vector2d& uv : {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(0.3, 0.7)}) {
    EXPECT_LT((fit->homography.apply(uv) - truth.apply(uv)).norm(), 0.003);
  }
}

TEST(Homography, RejectsFewerThanFourPoints) {
  auto pts = grid_points(true_h(), 2, 2);
  pts.pop_back();
  auto fit = fit_homography(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(fit.error().message.find("at least 4"), std::string::npos) << fit.error().message;
}

TEST(Homography, RejectsCollinearPoints) {
  const Homography truth(true_h());
  std::vector<Correspondence> pts;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector2d uv(0.1 * i, 0.2 + 0.1 * i);
    pts.push_back({uv, truth.apply(uv)});
  }
  auto fit = fit_homography(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("collinear"), std::string::npos) << fit.error().message;
}

TEST(Homography, RejectsThreeOfFourCollinear) {
  const Homography truth(true_h());
  std::vector<Correspondence> pts;
  for (const Eigen::Vector2d& uv :
       {Eigen::Vector2d(0.1, 0.1), Eigen::Vector2d(0.5, 0.1), Eigen::Vector2d(0.9, 0.1), Eigen::Vector2d(0.5, 0.8)}) {
    pts.push_back({uv, truth.apply(uv)});
  }
  auto fit = fit_homography(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("degenerate"), std::string::npos) << fit.error().message;
}

TEST(Homography, RejectsCoincidentAndNonFinitePoints) {
  std::vector<Correspondence> same(5, Correspondence{{0.5, 0.5}, {0.2, 0.3}});
  EXPECT_FALSE(fit_homography(same).ok());
  auto pts = grid_points(true_h(), 2, 3);
  pts[2].plane_m.x() = std::nan("");
  auto fit = fit_homography(pts);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.error().message.find("correspondence 2"), std::string::npos) << fit.error().message;
}

TEST(ShelfCalibration, JsonRoundTrips) {
  ShelfCalibration c;
  c.shelf_to_gantry = Homography(true_h());
  c.fixed_m = 0.31;
  c.rms_error_m = 0.0015;
  c.points = 9;
  auto back = shelf_calibration_from_json(to_json(c));
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_NEAR((back->shelf_to_gantry.matrix() - c.shelf_to_gantry.matrix()).norm(), 0.0, 1e-12);
  EXPECT_EQ(back->plane_axes, c.plane_axes);
  EXPECT_EQ(back->fixed_axis, c.fixed_axis);
  EXPECT_DOUBLE_EQ(back->fixed_m, 0.31);
  EXPECT_EQ(back->points, 9u);
}

TEST(ShelfCalibration, RejectionsNameTheKey) {
  ShelfCalibration c;
  auto j = to_json(c);
  j["shelf_to_gantry"][1][2] = "x";
  auto r = shelf_calibration_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "calibration.shelf_to_gantry[1][2]: must be a number, got \"x\"");

  j = to_json(c);
  j["shelf_to_gantry"] = {{1, 2, 3}, {2, 4, 6}, {0, 0, 1}};
  r = shelf_calibration_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "calibration.shelf_to_gantry: must be invertible, got a determinant of 0");

  j = to_json(c);
  j["plane_axes"] = {"gantry_x_m", "yaw_deg"};
  r = shelf_calibration_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "calibration.plane_axes[1]: must be one of gantry_x_m, gantry_y_m, gantry_z_m, got \"yaw_deg\"");

  j = to_json(c);
  j["fixed_axis"] = "gantry_x_m";
  r = shelf_calibration_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "calibration.plane_axes: must be two distinct gantry axes, neither of them fixed_axis (gantry_x_m), got "
            "[\"gantry_x_m\", \"gantry_z_m\"]");

  j = to_json(c);
  j.erase("shelf_to_gantry");
  r = shelf_calibration_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "calibration.shelf_to_gantry: required");

  j = to_json(c);
  j["homogrpahy"] = 1;
  r = shelf_calibration_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "calibration.homogrpahy: unknown key (allowed: shelf_to_gantry, plane_axes, fixed_axis, fixed_m, "
            "rms_error_m, points)");
}

}  // namespace
}  // namespace grasp::calib
