#pragma once
// The shelf calibration's one code path, shared by `grasp-fw calibrate-shelf` (jogged points or a
// marker board in a snapshot) and `grasp-bench calibrate` (markers rendered by the simulator):
// correspondences -> homography -> the "calibration" section, with the same error figures.
//
// The fit is RANSAC (cv::findHomography, firmware/calib/cv) when this build has OpenCV's calib3d;
// without it (the aarch64 cross build) kAuto falls back to the Eigen normalized DLT
// (calib::fit_homography) and the report says so; kRansac then fails naming what is missing.
// Marker boards need contrib's aruco as well: board_points() fails without it, by name.
//
// Calibration time only (allocates). No I/O.

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "grasp/calib/homography.hpp"
#include "grasp/calib/shelf_inputs.hpp"
#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

// What a build without the OpenCV half lacks, as the errors and the fallback note name it.
inline constexpr const char* kNoOpenCvCalib =
    "this grasp-fw was built without OpenCV's calib3d and aruco modules (libopencv-calib3d-dev, "
    "libopencv-contrib-dev)";

[[nodiscard]] bool have_opencv_calibration() noexcept;

enum class ShelfFitMethod : std::uint8_t { kAuto, kRansac, kDlt };

struct ShelfFitOptions {
  ShelfFitMethod method = ShelfFitMethod::kAuto;
  double ransac_threshold_mm = 10.0;
  std::array<std::string, 2> plane_axes{"gantry_x_m", "gantry_z_m"};
  std::string fixed_axis = "gantry_y_m";
  double fixed_m = 0.0;
};

struct ShelfFit {
  calib::ShelfCalibration calibration;
  std::string method;            // "RANSAC (cv::findHomography)" or "normalized DLT (Eigen)"
  std::string note;              // why the DLT was used, when it was a fallback
  std::size_t points = 0;        // given
  std::vector<bool> inlier;      // per point (all true for the DLT)
  std::vector<double> error_mm;  // per point
  double rms_mm = 0.0;           // over the inliers
  double max_mm = 0.0;
};

Result<ShelfFit> fit_shelf(std::span<const calib::Correspondence> points, const ShelfFitOptions& options);

// The report both verbs print: method, inliers, rejected points (by label when given), errors.
std::string describe(const ShelfFit& fit, std::span<const std::string> labels = {});

// Detected board markers as correspondences (calib_cv::detect_board), with a line about what was
// found, missing and unknown in `summary`.
Result<std::vector<calib::Correspondence>> board_points(const image::RgbImage& shelf, const calib::BoardLayout& layout,
                                                        std::string& summary);

}  // namespace grasp::app
