#pragma once
// Shelf-camera image -> gantry-plane homography.
//
// Placement needs to know where on the gantry a point of the shelf image is: the goal
// regions are boxes in normalized shelf-image coordinates, the arm moves in metres. The shelf
// front is (close to) a plane, so one 3x3 homography H maps it:
//   [a, b, 1]^T ~ H · [u, v, 1]^T
// with (u, v) normalized shelf-image coordinates ([0,1], (0,0) top-left) and (a, b) the two
// gantry axes spanning that plane, in metres (which axes, and the value of the third, are in
// ShelfCalibration, not here).
//
// The fit is the normalized Direct Linear Transform (Hartley & Zisserman, Alg. 4.2): each
// point set is translated to its centroid and scaled to mean distance sqrt(2), the 2n x 9
// system is solved by SVD (the right singular vector of the smallest singular value), and the
// result is de-normalized. Normalization is what makes DLT numerically sound; without it the
// pixel/metre scales differ by orders of magnitude and noise is amplified.
//
// Pure logic, no I/O. Allocates (call at start-up / calibration time, not in the RT loop).
// apply() is RT-safe.

#include <array>
#include <cstddef>
#include <span>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "grasp/proto/result.hpp"

namespace grasp::calib {

// One image point and where it is in the gantry plane.
struct Correspondence {
  Eigen::Vector2d image;    // normalized shelf-image coordinates [0,1]
  Eigen::Vector2d plane_m;  // gantry-plane coordinates, metres
};

class Homography {
 public:
  // Identity.
  Homography() noexcept : h_(Eigen::Matrix3d::Identity()) {}
  // Scaled so h(2,2) = 1 when that is possible (a pure convention, H is defined up to scale).
  explicit Homography(const Eigen::Matrix3d& h) noexcept;

  // RT-safe. Maps an image point to the plane. Points on the line at infinity (w ~ 0) give
  // NaN so they can never become a gantry command unnoticed.
  [[nodiscard]] Eigen::Vector2d apply(const Eigen::Vector2d& image) const noexcept;
  // The inverse map (plane -> image); invalid (NaN) if H is singular.
  [[nodiscard]] Eigen::Vector2d apply_inverse(const Eigen::Vector2d& plane_m) const noexcept;

  [[nodiscard]] const Eigen::Matrix3d& matrix() const noexcept { return h_; }

 private:
  Eigen::Matrix3d h_;
};

struct FitOptions {
  // Reject the fit when sigma_8 / sigma_1 of the normalized DLT matrix is below this: the
  // points do not determine a unique homography (collinear, coincident, too few distinct).
  double min_singular_ratio = 1e-9;
  // Reject when the fitted (normalized) H is this close to singular: e.g. three of four
  // points collinear, which admits only a rank-deficient "homography".
  double min_condition = 1e-9;
};

struct FitReport {
  Homography homography;
  double rms_error_m = 0.0;  // reprojection error in the plane, over the fitted points
  double max_error_m = 0.0;
  std::size_t points = 0;
};

// Fits H from >= 4 correspondences. Errors (kInvalidArgument), each naming what was wrong:
// fewer than 4 points, a non-finite coordinate (names the index), degenerate configurations
// (collinear or coincident points in either set).
Result<FitReport> fit_homography(std::span<const Correspondence> points, const FitOptions& options = {});

// RMS and max distance between H(image_i) and plane_i.
struct ReprojectionError {
  double rms_m = 0.0;
  double max_m = 0.0;
};
ReprojectionError reprojection_error(const Homography& h, std::span<const Correspondence> points) noexcept;

// The calibration as stored in the firmware config, key "calibration":
//   {"shelf_to_gantry": [[h00,h01,h02],[h10,h11,h12],[h20,h21,h22]],
//    "plane_axes": ["gantry_x_m", "gantry_z_m"],   // which gantry joints (a, b) are
//    "fixed_axis": "gantry_y_m", "fixed_m": 0.35,  // the third axis, held while placing
//    "rms_error_m": 0.0012, "points": 6}
// Axis names are the control joint names (grasp/control/types.hpp joint_name()).
struct ShelfCalibration {
  Homography shelf_to_gantry;
  std::array<std::string, 2> plane_axes{"gantry_x_m", "gantry_z_m"};
  std::string fixed_axis = "gantry_y_m";
  double fixed_m = 0.0;
  double rms_error_m = 0.0;
  std::size_t points = 0;
};

nlohmann::json to_json(const ShelfCalibration& c);
// Validates shape, finiteness, axis names (distinct gantry axes) and that H is invertible;
// the error names the key ("calibration.shelf_to_gantry[1][2]: must be a number, got \"x\"").
Result<ShelfCalibration> shelf_calibration_from_json(const nlohmann::json& j);

}  // namespace grasp::calib
