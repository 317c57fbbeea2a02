#include "grasp/calib/homography.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "gantry_axes.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::calib {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Hartley normalization: centroid to the origin, mean distance sqrt(2).
// Returns false when every point coincides (no scale can be defined).
bool normalizing_transform(std::span<const Eigen::Vector2d> pts, Eigen::Matrix3d& t) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double mean_dist = 0.0;
  for (const auto& p : pts) mean_dist += (p - c).norm();
  mean_dist /= static_cast<double>(pts.size());
  if (!(mean_dist > 1e-12)) return false;
  const double s = std::sqrt(2.0) / mean_dist;
  t << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return true;
}

Eigen::Vector2d project(const Eigen::Matrix3d& h, const Eigen::Vector2d& p) noexcept {
  const Eigen::Vector3d q = h * Eigen::Vector3d(p.x(), p.y(), 1.0);
  if (!(std::abs(q.z()) > 1e-12) || !std::isfinite(q.z())) return {kNaN, kNaN};
  return {q.x() / q.z(), q.y() / q.z()};
}

// All points (within tolerance, relative to the spread) on one line?
bool collinear(std::span<const Eigen::Vector2d> pts) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const double hi = es.eigenvalues()(1);
  const double lo = es.eigenvalues()(0);
  return !(hi > 0.0) || lo <= 1e-10 * hi;
}

}  // namespace

Homography::Homography(const Eigen::Matrix3d& h) noexcept : h_(h) {
  if (std::abs(h_(2, 2)) > 1e-12) h_ /= h_(2, 2);
}

Eigen::Vector2d Homography::apply(const Eigen::Vector2d& image) const noexcept { return project(h_, image); }

Eigen::Vector2d Homography::apply_inverse(const Eigen::Vector2d& plane_m) const noexcept {
  bool invertible = false;
  Eigen::Matrix3d inv;
  double det = 0.0;
  h_.computeInverseAndDetWithCheck(inv, det, invertible, 1e-15);
  if (!invertible) return {kNaN, kNaN};
  return project(inv, plane_m);
}

ReprojectionError reprojection_error(const Homography& h, std::span<const Correspondence> points) noexcept {
  ReprojectionError e;
  if (points.empty()) return e;
  double sum_sq = 0.0;
  for (const auto& c : points) {
    const double d = (h.apply(c.image) - c.plane_m).norm();
    const double dd = std::isfinite(d) ? d : std::numeric_limits<double>::infinity();
    sum_sq += dd * dd;
    e.max_m = std::max(e.max_m, dd);
  }
  e.rms_m = std::sqrt(sum_sq / static_cast<double>(points.size()));
  return e;
}

Result<FitReport> fit_homography(std::span<const Correspondence> points, const FitOptions& options) {
  const std::size_t n = points.size();
  if (n < 4) {
    return make_error(ErrorCode::kInvalidArgument,
                      "homography fit needs at least 4 correspondences, got " + std::to_string(n));
  }
  std::vector<Eigen::Vector2d> img(n), pln(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!points[i].image.allFinite() || !points[i].plane_m.allFinite()) {
      return make_error(ErrorCode::kInvalidArgument,
                        "correspondence " + std::to_string(i) + ": coordinates must be finite");
    }
    img[i] = points[i].image;
    pln[i] = points[i].plane_m;
  }
  if (collinear(img)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "degenerate correspondences: the image points are collinear or coincide");
  }
  if (collinear(pln)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "degenerate correspondences: the gantry points are collinear or coincide");
  }
  Eigen::Matrix3d t_img, t_pln;
  if (!normalizing_transform(img, t_img) || !normalizing_transform(pln, t_pln)) {
    return make_error(ErrorCode::kInvalidArgument, "degenerate correspondences: all points coincide");
  }

  // Each pair gives two rows of A·h = 0 (h = H row-major), from x' × (H x) = 0.
  Eigen::MatrixXd a(static_cast<Eigen::Index>(2 * n), 9);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = t_img * Eigen::Vector3d(img[i].x(), img[i].y(), 1.0);
    const Eigen::Vector3d xp = t_pln * Eigen::Vector3d(pln[i].x(), pln[i].y(), 1.0);
    const auto r = static_cast<Eigen::Index>(2 * i);
    a.row(r) << 0, 0, 0, -xp.z() * x.x(), -xp.z() * x.y(), -xp.z() * x.z(), xp.y() * x.x(), xp.y() * x.y(),
        xp.y() * x.z();
    a.row(r + 1) << xp.z() * x.x(), xp.z() * x.y(), xp.z() * x.z(), 0, 0, 0, -xp.x() * x.x(), -xp.x() * x.y(),
        -xp.x() * x.z();
  }
  // With exactly 4 points A is 8x9; pad to 9 rows so the thin SVD still yields 9 singular values.
  if (a.rows() < 9) {
    a.conservativeResize(9, 9);
    a.row(8).setZero();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv(0) > 0.0) || sv(7) < options.min_singular_ratio * sv(0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "degenerate correspondences: they do not determine a unique homography");
  }
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d hn;
  hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  // A homography of a well-spread set is far from singular; a rank-deficient one means three
  // or more points were (nearly) collinear and the rest could not pin it down.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd_h(hn);
  const auto& shv = svd_h.singularValues();
  if (!(shv(0) > 0.0) || shv(2) < options.min_condition * shv(0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "degenerate correspondences: the fitted homography is singular (three or more "
                      "points collinear?)");
  }
  const Eigen::Matrix3d full = t_pln.inverse() * hn * t_img;
  FitReport report;
  report.homography = Homography(full);
  report.points = n;
  const ReprojectionError err = reprojection_error(report.homography, points);
  report.rms_error_m = err.rms_m;
  report.max_error_m = err.max_m;
  if (!std::isfinite(report.rms_error_m)) {
    return make_error(ErrorCode::kInvalidArgument, "degenerate correspondences: a fitted point maps to infinity");
  }
  return report;
}

nlohmann::json to_json(const ShelfCalibration& c) {
  nlohmann::json h = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    h.push_back({c.shelf_to_gantry.matrix()(r, 0), c.shelf_to_gantry.matrix()(r, 1), c.shelf_to_gantry.matrix()(r, 2)});
  }
  return {{"shelf_to_gantry", h},         {"plane_axes", {c.plane_axes[0], c.plane_axes[1]}},
          {"fixed_axis", c.fixed_axis},   {"fixed_m", c.fixed_m},
          {"rms_error_m", c.rms_error_m}, {"points", c.points}};
}

Result<ShelfCalibration> shelf_calibration_from_json(const nlohmann::json& j) {
  ShelfCalibration c;
  session::JsonSection s(j, "calibration",
                         {"shelf_to_gantry", "plane_axes", "fixed_axis", "fixed_m", "rms_error_m", "points"});
  s.required("shelf_to_gantry");
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  if (const auto* h = s.array("shelf_to_gantry", 3, 3, "rows of 3 numbers")) {
    constexpr double kAny = std::numeric_limits<double>::max();
    for (std::size_t r = 0; r < 3; ++r) {
      std::vector<double> row;
      if (!s.numbers_value((*h)[r], s.path("shelf_to_gantry") + "[" + std::to_string(r) + "]", 3, 3, -kAny, kAny, row))
        break;
      for (std::size_t col = 0; col < 3; ++col)
        m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(col)) = row[col];
    }
    if (s.ok() && !(std::abs(m.determinant()) > 1e-15))
      s.fail("shelf_to_gantry", "must be invertible, got a determinant of " + session::format_number(m.determinant()));
  }
  c.shelf_to_gantry = Homography(m);
  detail::parse_gantry_axes(s, c.plane_axes, c.fixed_axis);
  s.number("fixed_m", -10.0, 10.0, c.fixed_m).number("rms_error_m", 0.0, 10.0, c.rms_error_m);
  s.integer("points", 0, 100000, c.points);
  if (auto st = s.status(); !st) return st.error();
  return c;
}

}  // namespace grasp::calib
