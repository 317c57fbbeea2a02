// grasp-bench calibrate --board: an ArUco board drawn into the simulated shelf view. Each marker
// is pasted (perspective-warped) where the shelf camera sees a square of marker_m centred on the
// jaw midpoint of one calibration pose, on the plane of the placing depth; calib_cv detects the
// markers and app::fit_shelf fits them, as `grasp-fw calibrate-shelf --image --board` does.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "grasp/experiments/calibrate.hpp"
#include "grasp/sim/arm.hpp"

#ifdef GRASP_HAVE_CALIB_CV
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "grasp/calib_cv/board_detect.hpp"
#endif

namespace grasp::experiments {

#ifdef GRASP_HAVE_CALIB_CV
namespace {

constexpr double kBoardMarker_m = 0.08;  // printed marker side (black square with its white margin: x 1.5)
constexpr int kMarkerPx = 96;

// Pastes `marker` (RGB, square) onto `frame` over the image quad `quad` (marker TL, TR, BR, BL).
void paste(const image::RgbImage& marker, const std::vector<cv::Point2f>& quad, cv::Mat& frame) {
  const float s = static_cast<float>(marker.width);
  const std::vector<cv::Point2f> src{{0, 0}, {s, 0}, {s, s}, {0, s}};
  const cv::Mat m = cv::getPerspectiveTransform(src, quad);
  const cv::Mat tile(static_cast<int>(marker.height), static_cast<int>(marker.width), CV_8UC3,
                     const_cast<std::uint8_t*>(marker.pixels.data()));  // NOLINT: read only
  cv::Mat warped, mask;
  cv::warpPerspective(tile, warped, m, frame.size(), cv::INTER_LINEAR);
  cv::warpPerspective(cv::Mat(tile.size(), CV_8UC1, cv::Scalar(255)), mask, m, frame.size(), cv::INTER_NEAREST);
  warped.copyTo(frame, mask);
}

// The image corners of one board marker centred at `c` (the claw's point at a calibration pose),
// in reading order: seen from the other side the square is mirrored, so left and right swap.
Result<std::vector<cv::Point2f>> marker_quad(const sim::CameraModel& cam, const Eigen::Vector3d& c) {
  const double h = 0.5 * kBoardMarker_m;
  std::vector<cv::Point2f> quad;
  for (const Eigen::Vector3d& d :
       {Eigen::Vector3d(-h, 0, h), Eigen::Vector3d(h, 0, h), Eigen::Vector3d(h, 0, -h), Eigen::Vector3d(-h, 0, -h)}) {
    Eigen::Vector2d px;
    if (!cam.project(c + d, px)) return make_error(ErrorCode::kInvalidArgument, "board marker behind the camera");
    quad.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
  }
  const cv::Point2f a = quad[1] - quad[0], b = quad[3] - quad[0];
  if (a.x * b.y - a.y * b.x < 0) {
    std::swap(quad[0], quad[1]);
    std::swap(quad[2], quad[3]);
  }
  return quad;
}

}  // namespace

Result<SimCalibrationResult> calibrate_board_in_sim(const sim::WorldConfig& cfg, const SimCalibrationOptions& options) {
  sim::Scenario empty;
  empty.seed = options.seed;
  // The arm parked out of the view (front-left corner, low), as for the rendered markers.
  empty.arm_start.gantry_x_m = 0.0;
  empty.arm_start.gantry_y_m = -0.10;
  empty.arm_start.gantry_z_m = 0.0;
  empty.arm_start.pitch_deg = 0.0;
  auto world = sim::World::create(cfg, empty);
  if (!world) return world.error();
  const sim::ArmGeometry& geo = cfg.arm.geometry;
  sim::JointState probe;
  probe.pitch_deg = options.place_pitch_deg;
  const double gantry_y = options.jaw_depth_m - sim::claw_pose(geo, probe).t.y();

  sim::Renderer renderer;
  std::vector<sim::DrawItem> items;
  image::RgbImage img;
  world->draw_list(CameraId::kShelf, items);
  const sim::CameraModel cam = world->camera(CameraId::kShelf);
  renderer.render(items, cam, world->lighting(), world->frame_seed(CameraId::kShelf), img);
  cv::Mat frame(static_cast<int>(img.height), static_cast<int>(img.width), CV_8UC3, img.pixels.data());

  calib::BoardLayout layout;
  layout.fixed_m = gantry_y;
  SimCalibrationResult r;
  int id = 0;
  for (double gx : options.gantry_x_m) {
    for (double gz : options.gantry_z_m) {
      sim::JointState q;
      q.gantry_x_m = gx;
      q.gantry_y_m = gantry_y;
      q.gantry_z_m = gz;
      q.pitch_deg = options.place_pitch_deg;
      auto quad = marker_quad(cam, sim::claw_pose(geo, q).t);
      if (!quad) return quad.error();
      auto marker = calib::draw_aruco_marker(layout.dictionary, id, kMarkerPx * 2 / 3, kMarkerPx / 6);
      if (!marker) return marker.error();
      paste(*marker, *quad, frame);
      layout.markers.push_back({id, Eigen::Vector2d(gx, gz)});
      ++id;
      ++r.markers;
    }
  }
  std::string summary;
  auto pts = app::board_points(img, layout, summary);
  if (!pts) return pts.error();
  r.points = *pts;
  app::ShelfFitOptions fo;
  fo.method = options.fit_method;
  fo.ransac_threshold_mm = options.ransac_threshold_mm;
  fo.fixed_m = gantry_y;
  auto fit = app::fit_shelf(r.points, fo);
  if (!fit) return fit.error();
  r.fit = *fit;
  r.gantry_y_m = gantry_y;
  r.place_pitch_deg = options.place_pitch_deg;
  r.rms_error_m = fit->calibration.rms_error_m;
  r.max_error_m = fit->max_mm / 1000.0;
  r.calibration.place_pitch_deg = options.place_pitch_deg;
  r.calibration.shelf = fit->calibration;
  r.board_image = std::move(img);
  r.board = layout;
  return r;
}
#else
Result<SimCalibrationResult> calibrate_board_in_sim(const sim::WorldConfig&, const SimCalibrationOptions&) {
  return make_error(ErrorCode::kUnsupported,
                    std::string("marker-board calibration unavailable: ") + app::kNoOpenCvCalib);
}
#endif

}  // namespace grasp::experiments
