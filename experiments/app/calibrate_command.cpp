// grasp-bench calibrate: the shelf calibration in the simulator, through the firmware's fit.
#include "calibrate_command.hpp"

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/sim_config.hpp"
#include "grasp/image/file.hpp"

namespace grasp::experiments {
namespace {

int fail(const std::string& what) {
  std::fprintf(stderr, "grasp-bench: %s\n", what.c_str());
  return 1;
}

std::string fmt_label(std::size_t i) {
  std::string label = "m";  // the --points-out file's labels
  label += std::to_string(i + 1);
  return label;
}

}  // namespace

// The shelf fit through app::fit_shelf, as grasp-fw calibrate-shelf runs it (RANSAC where OpenCV's
// calib3d is built), with the same report; --points-out writes the detected markers as a
// calibrate-shelf points file, so the firmware verb can be checked against these figures.
int run_calibrate_command(const std::string& cal_out, const std::string& points_out, const std::string& method,
                          double threshold_mm, const std::string& board_png) {
  SimCalibrationOptions options;
  options.ransac_threshold_mm = threshold_mm;
  const bool board = !board_png.empty();
  options.fit_method = method == "dlt"      ? app::ShelfFitMethod::kDlt
                       : method == "ransac" ? app::ShelfFitMethod::kRansac
                                            : app::ShelfFitMethod::kAuto;
  auto r = board ? calibrate_board_in_sim(experiment_world_config(), options)
                 : calibrate_in_sim(experiment_world_config(), options);
  if (!r) return fail(r.error().describe());
  if (board) {
    std::printf("sim calibration: an ArUco board of %zu markers in the shelf image, %zu points detected\n", r->markers,
                r->points.size());
    if (auto s = image::write_png_file(board_png, image::ImageView::of(r->board_image)); !s)
      return fail(s.error().describe());
    std::printf("  wrote the shelf view to %s\n", board_png.c_str());
    // The board as grasp-fw calibrate-shelf --board reads it, next to the view.
    nlohmann::json markers = nlohmann::json::array();
    for (const auto& m : r->board.markers)
      markers.push_back({{"id", m.id}, {"center_m", {m.center_m.x(), m.center_m.y()}}});
    const nlohmann::json layout = {
        {"dictionary", r->board.dictionary}, {"fixed_m", r->board.fixed_m}, {"markers", markers}};
    const std::string layout_path = board_png + ".board.json";
    std::ofstream lf(layout_path);
    lf << layout.dump(2) << '\n';
    if (!lf) return fail("cannot write " + layout_path);
    std::printf("  wrote the board layout to %s\n", layout_path.c_str());
  } else {
    std::printf("sim calibration: %zu of %zu markers detected in the shelf image\n", r->points.size(), r->markers);
  }
  std::vector<std::string> labels;  // as in the --points-out file
  for (std::size_t i = 0; i < r->points.size(); ++i) labels.push_back(fmt_label(i));
  std::fputs(app::describe(r->fit, labels).c_str(), stdout);
  if (!board) std::printf("  error at held-out points between them:    rms %.2f mm\n", 1000.0 * r->holdout_rms_m);
  if (!points_out.empty() && !board) {
    std::ofstream p(points_out);
    p << jogged_points_text(*r);
    if (!p) return fail("cannot write " + points_out);
    std::printf("  wrote the points to %s\n", points_out.c_str());
  }
  const nlohmann::json section = {{"calibration", calib::to_json(r->calibration.shelf)}};
  if (!cal_out.empty()) {
    std::ofstream f(cal_out);
    f << section.dump(2) << '\n';
    if (!f) return fail("cannot write " + cal_out);
    std::printf("  wrote %s\n", cal_out.c_str());
  } else {
    std::printf("%s\n", section.dump(2).c_str());
  }
  return 0;
}

}  // namespace grasp::experiments
