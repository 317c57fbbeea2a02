#include "grasp/experiments/calibrate.hpp"

#include <gtest/gtest.h>

#include "grasp/calib/shelf_inputs.hpp"
#include "grasp/experiments/sim_config.hpp"

namespace grasp::experiments {
namespace {

TEST(SimCalibration, TheDefaultFitIsThePlainDltTheExperimentsWereRunWith) {
  auto r = calibrate_in_sim(experiment_world_config());
  ASSERT_TRUE(r.ok()) << r.error().describe();
  auto plain = calib::fit_homography(r->points);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(r->calibration.shelf.shelf_to_gantry.matrix(), plain->homography.matrix());
  EXPECT_EQ(r->rms_error_m, plain->rms_error_m);
  EXPECT_EQ(r->fit.method, "normalized DLT (Eigen)");
}

TEST(SimCalibration, ThePointsFileGivesTheFirmwareVerbTheSameFitAndFigures) {
  SimCalibrationOptions o;
  o.fit_method = app::ShelfFitMethod::kAuto;
  auto r = calibrate_in_sim(experiment_world_config(), o);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  // What grasp-fw calibrate-shelf --points does with the file grasp-bench calibrate --points-out writes.
  auto pts = calib::parse_jogged_points(jogged_points_text(*r), 0, 0, {"gantry_x_m", "gantry_z_m"}, "gantry_y_m");
  ASSERT_TRUE(pts.ok()) << pts.error().describe();
  ASSERT_EQ(pts->points.size(), r->points.size());
  EXPECT_NEAR(pts->fixed_m, r->gantry_y_m, 1e-12);
  app::ShelfFitOptions fo;
  fo.fixed_m = pts->fixed_m;
  fo.ransac_threshold_mm = o.ransac_threshold_mm;
  auto fw = app::fit_shelf(pts->points, fo);
  ASSERT_TRUE(fw.ok()) << fw.error().describe();
  EXPECT_EQ(fw->method, r->fit.method);
  EXPECT_NEAR((fw->calibration.shelf_to_gantry.matrix() - r->calibration.shelf.shelf_to_gantry.matrix()).norm(), 0.0,
              1e-9);
  EXPECT_NEAR(fw->rms_mm, r->fit.rms_mm, 1e-9);
  EXPECT_NEAR(fw->max_mm, r->fit.max_mm, 1e-9);
  EXPECT_LT(fw->rms_mm, 20.0);
}

TEST(SimCalibration, AnArucoBoardInTheShelfViewGoesThroughTheBoardPath) {
  SimCalibrationOptions o;
  o.fit_method = app::ShelfFitMethod::kAuto;
  auto r = calibrate_board_in_sim(experiment_world_config(), o);
  if (!app::have_opencv_calibration()) {
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().message, std::string("marker-board calibration unavailable: ") + app::kNoOpenCvCalib);
    return;
  }
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->markers, 16u);
  EXPECT_EQ(r->points.size(), 16u);  // every marker found, one centre each
  EXPECT_EQ(r->fit.method, "RANSAC (cv::findHomography)");
  // Marker centres are exact in perspective, unlike detected box centres: millimetres, not centimetres.
  EXPECT_LT(r->fit.rms_mm, 3.0);
  EXPECT_EQ(r->calibration.shelf.points, 16u);
}

}  // namespace
}  // namespace grasp::experiments
