#include "grasp/experiments/calibrate.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "grasp/perception/embedded_detector.hpp"
#include "grasp/sim/arm.hpp"

namespace grasp::experiments {
namespace {

constexpr sim::Rgb kMarkerColour{214, 30, 34};  // the embedded detector's "red"
constexpr double kMarkerSize_m = 0.06;          // ~30 px across in the 640 px shelf view at 1.1 m

// The arm out of the shelf camera's view (front-left corner, low), so it hides no marker.
sim::JointState parked_pose() {
  sim::JointState q;
  q.gantry_x_m = 0.0;
  q.gantry_y_m = -0.10;
  q.gantry_z_m = 0.0;
  q.pitch_deg = 0.0;
  return q;
}

struct MarkerShot {
  bool found = false;
  Eigen::Vector2d image = Eigen::Vector2d::Zero();
};

// Gantry y that puts the jaws at jaw_depth_m with yaw 0 and the placing pitch.
double placing_gantry_y(const sim::ArmGeometry& geo, const SimCalibrationOptions& options) {
  sim::JointState probe;
  probe.pitch_deg = options.place_pitch_deg;
  const double jaw_ahead_m = sim::claw_pose(geo, probe).t.y();
  return options.jaw_depth_m - jaw_ahead_m;
}

sim::DrawItem marker_at(const Eigen::Vector3d& position) {
  sim::DrawItem marker;
  marker.primitive = sim::Primitive::kBox;
  marker.pose.t = position;
  marker.size_m = Eigen::Vector3d::Constant(kMarkerSize_m);
  marker.colour = kMarkerColour;
  return marker;
}

}  // namespace

namespace {

// The fit over the detected markers, through the same app::fit_shelf as grasp-fw calibrate-shelf,
// and its figures into `r`.
Status fit_markers(const SimCalibrationOptions& options, double gantry_y, SimCalibrationResult& r) {
  app::ShelfFitOptions fo;
  fo.method = options.fit_method;
  fo.ransac_threshold_mm = options.ransac_threshold_mm;
  fo.plane_axes = {"gantry_x_m", "gantry_z_m"};
  fo.fixed_axis = "gantry_y_m";
  fo.fixed_m = gantry_y;
  auto fit = app::fit_shelf(r.points, fo);
  if (!fit) {
    return make_error(fit.error().code, "sim calibration (" + std::to_string(r.points.size()) + " of " +
                                            std::to_string(r.markers) + " markers detected): " + fit.error().message);
  }
  r.fit = *fit;
  r.gantry_y_m = gantry_y;
  r.place_pitch_deg = options.place_pitch_deg;
  r.rms_error_m = fit->calibration.rms_error_m;
  r.max_error_m = fit->max_mm / 1000.0;
  r.calibration.place_pitch_deg = options.place_pitch_deg;
  r.calibration.shelf = fit->calibration;
  return {};
}

}  // namespace

Result<SimCalibrationResult> calibrate_in_sim(const sim::WorldConfig& cfg, const SimCalibrationOptions& options) {
  sim::Scenario empty;
  empty.seed = options.seed;
  empty.arm_start = parked_pose();
  auto world = sim::World::create(cfg, empty);
  if (!world) return world.error();
  const sim::ArmGeometry& geo = cfg.arm.geometry;
  const double gantry_y = placing_gantry_y(geo, options);

  auto det = perception::EmbeddedDetector::create();
  if (!det) return det.error();
  sim::Renderer renderer;
  std::vector<sim::DrawItem> items;
  image::RgbImage img;
  const std::vector<std::string> query{"red marker"};

  auto shoot = [&](double gx, double gz) -> Result<MarkerShot> {
    sim::JointState q;
    q.gantry_x_m = gx;
    q.gantry_y_m = gantry_y;
    q.gantry_z_m = gz;
    q.pitch_deg = options.place_pitch_deg;
    const sim::Pose jaw = sim::claw_pose(geo, q);
    world->draw_list(CameraId::kShelf, items);
    items.push_back(marker_at(jaw.t));
    renderer.render(items, world->camera(CameraId::kShelf), world->lighting(), world->frame_seed(CameraId::kShelf),
                    img);
    auto d = (*det)->detect(img, query);
    if (!d) return d.error();
    MarkerShot s;
    if (!d->empty()) {
      s.found = true;
      s.image = {d->front().box.cx, d->front().box.cy};
    }
    return s;
  };

  SimCalibrationResult r;
  for (double gx : options.gantry_x_m) {
    for (double gz : options.gantry_z_m) {
      auto s = shoot(gx, gz);
      if (!s) return s.error();
      ++r.markers;
      if (s->found) r.points.push_back({s->image, Eigen::Vector2d(gx, gz)});
    }
  }
  if (auto st = fit_markers(options, gantry_y, r); !st) return st.error();

  // Held-out check: points between the grid points, detected the same way.
  std::vector<calib::Correspondence> check;
  for (std::size_t i = 0; i + 1 < options.gantry_x_m.size(); ++i) {
    for (std::size_t j = 0; j + 1 < options.gantry_z_m.size(); ++j) {
      const double gx = 0.5 * (options.gantry_x_m[i] + options.gantry_x_m[i + 1]);
      const double gz = 0.5 * (options.gantry_z_m[j] + options.gantry_z_m[j + 1]);
      auto s = shoot(gx, gz);
      if (!s) return s.error();
      if (s->found) check.push_back({s->image, Eigen::Vector2d(gx, gz)});
    }
  }
  r.holdout_rms_m = calib::reprojection_error(r.calibration.shelf.shelf_to_gantry, check).rms_m;
  return r;
}

std::string jogged_points_text(const SimCalibrationResult& r) {
  std::string out =
      "# grasp-bench calibrate: the markers the shelf camera detected, as grasp-fw calibrate-shelf reads them\n";
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const auto& c = r.points[i];
    std::string label = "m";  // (operator+ on a literal trips GCC 12's -Wrestrict false positive)
    label += std::to_string(i + 1);
    const nlohmann::json line = {{"label", label},
                                 {"pose",
                                  {{"gantry_x_m", c.plane_m.x()},
                                   {"gantry_y_m", r.gantry_y_m},
                                   {"gantry_z_m", c.plane_m.y()},
                                   {"pitch_deg", r.place_pitch_deg}}},
                                 {"uv", {c.image.x(), c.image.y()}}};
    out += line.dump() + "\n";
  }
  return out;
}

}  // namespace grasp::experiments
