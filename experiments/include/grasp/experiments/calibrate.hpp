#pragma once
// Calibration in the simulator: the shelf-image -> gantry homography fitted from rendered
// markers, exactly as a user would on the real arm (docs/EXPERIMENTS.md, "Calibration"):
//   1. for each calibration point, the gantry is at a known position (x, y_place, z) with the
//      placing pitch and yaw 0; the marker sits at the jaw midpoint there (forward kinematics
//      of the sim arm) -- on the real arm the user jogs the claw, holding a marker, to it;
//   2. the shelf camera renders the scene with that one marker (the arm itself parked out of
//      view, as the marker would hide behind the wrist otherwise);
//   3. the marker is DETECTED in the shelf image by the embedded detector (query "red marker"),
//      not read from ground truth;
//   4. app::fit_shelf (the code path of `grasp-fw calibrate-shelf`) maps image (u, v) -> gantry
//      (x, z) at gantry y = y_place: the Eigen DLT by default, which the experiments' figures were
//      made with; `grasp-bench calibrate` asks for kAuto (RANSAC where OpenCV's calib3d is built).
// The result reports the reprojection error of the fit (metres in the gantry plane) and,
// because the sim knows the truth, the error at held-out check points.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "grasp/app/shelf_fit.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/experiments/episode.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {

struct SimCalibrationOptions {
  double place_pitch_deg = 40.0;
  double jaw_depth_m = 0.55;  // world y of the jaws when placing (middle of the shelf depth)
  std::vector<double> gantry_x_m = {0.10, 0.22, 0.34, 0.46};
  std::vector<double> gantry_z_m = {0.30, 0.42, 0.54, 0.65};
  std::uint64_t seed = 7;
  app::ShelfFitMethod fit_method = app::ShelfFitMethod::kDlt;
  // The detected box centre of a marker is not its 3D centre in perspective: off by up to 12 mm
  // here, systematically, so a tighter threshold rejects good points.
  double ransac_threshold_mm = 20.0;
};

struct SimCalibrationResult {
  PlaceCalibration calibration;
  std::vector<calib::Correspondence> points;  // detected markers (image) <-> gantry (x, z)
  std::size_t markers = 0;                    // rendered
  double rms_error_m = 0.0;                   // reprojection error over the fitted points
  double max_error_m = 0.0;
  double holdout_rms_m = 0.0;  // error at check points between the grid points
  app::ShelfFit fit;           // the fit as grasp-fw calibrate-shelf reports it (app::describe)
  double gantry_y_m = 0.0;     // the depth the points were taken at (the calibration's fixed_m)
  double place_pitch_deg = 0.0;
  image::RgbImage board_image;  // calibrate_board_in_sim: the shelf view with the board
  calib::BoardLayout board;     // calibrate_board_in_sim: the board's layout
};

// The same calibration from an ArUco board (dictionary 4x4_50, one 8 cm marker centred on the jaw
// midpoint of each calibration pose) drawn into the simulated shelf view, detected by calib_cv and
// fitted by app::fit_shelf: the path of `grasp-fw calibrate-shelf --image --board`. Errors in a
// build without OpenCV's aruco. The rendered view is in board_image.
Result<SimCalibrationResult> calibrate_board_in_sim(const sim::WorldConfig& cfg,
                                                    const SimCalibrationOptions& options = {});

// The detected points as a `grasp-fw calibrate-shelf --points` file: one JSON line per point with
// its gantry pose and normalized "uv", so the firmware verb can be run on the simulator's data.
std::string jogged_points_text(const SimCalibrationResult& r);

Result<SimCalibrationResult> calibrate_in_sim(const sim::WorldConfig& cfg, const SimCalibrationOptions& options = {});

}  // namespace grasp::experiments
