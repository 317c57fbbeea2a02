#pragma once
// The shelf homography fitted robustly: cv::findHomography with RANSAC, so one badly marked or
// mis-detected point is rejected instead of bending the whole map.
//
// The plane side is fitted in millimetres, so the RANSAC threshold is a distance on the shelf
// front (a point farther than threshold_mm from where H puts it is an outlier); OpenCV refines
// the inliers' fit with Levenberg-Marquardt. The result is scaled back to metres, the unit of
// the "calibration" section (calib::ShelfCalibration).
//
// Start-up / calibration time only (allocates).

#include <cstddef>
#include <span>
#include <vector>

#include "grasp/calib/homography.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::calib {

struct RansacOptions {
  double threshold_mm = 10.0;  // inlier distance on the plane
  int max_iterations = 2000;
  double confidence = 0.995;
};

struct RobustFit {
  FitReport fit;                 // over the inliers: rms/max error, points = inlier count
  std::vector<bool> inlier;      // one per input point
  std::vector<double> error_mm;  // one per input point: |H(image) - plane|
};

// Errors (kInvalidArgument): fewer than 4 points, non-finite coordinates, degenerate sets (the
// same checks and wording as fit_homography), no model with >= 4 inliers.
Result<RobustFit> fit_homography_ransac(std::span<const Correspondence> points, const RansacOptions& options = {});

}  // namespace grasp::calib
