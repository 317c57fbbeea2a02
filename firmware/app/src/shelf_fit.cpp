#include "grasp/app/shelf_fit.hpp"

#include <fmt/format.h>

#ifdef GRASP_HAVE_CALIB_CV
#include "grasp/calib_cv/board_detect.hpp"
#include "grasp/calib_cv/robust_fit.hpp"
#endif

namespace grasp::app {
namespace {

void fill_calibration(const calib::Homography& h, std::size_t inliers, double rms_m, const ShelfFitOptions& o,
                      ShelfFit& out) {
  out.calibration.shelf_to_gantry = h;
  out.calibration.plane_axes = o.plane_axes;
  out.calibration.fixed_axis = o.fixed_axis;
  out.calibration.fixed_m = o.fixed_m;
  out.calibration.rms_error_m = rms_m;
  out.calibration.points = inliers;
}

Result<ShelfFit> fit_dlt(std::span<const calib::Correspondence> points, const ShelfFitOptions& o) {
  auto fit = calib::fit_homography(points);
  if (!fit) return fit.error();
  ShelfFit out;
  out.method = "normalized DLT (Eigen)";
  out.points = points.size();
  out.inlier.assign(points.size(), true);
  for (const auto& c : points) out.error_mm.push_back(1000.0 * (fit->homography.apply(c.image) - c.plane_m).norm());
  out.rms_mm = 1000.0 * fit->rms_error_m;
  out.max_mm = 1000.0 * fit->max_error_m;
  fill_calibration(fit->homography, points.size(), fit->rms_error_m, o, out);
  return out;
}

}  // namespace

bool have_opencv_calibration() noexcept {
#ifdef GRASP_HAVE_CALIB_CV
  return true;
#else
  return false;
#endif
}

Result<ShelfFit> fit_shelf(std::span<const calib::Correspondence> points, const ShelfFitOptions& o) {
  if (o.method == ShelfFitMethod::kDlt) return fit_dlt(points, o);
#ifdef GRASP_HAVE_CALIB_CV
  calib::RansacOptions ro;
  ro.threshold_mm = o.ransac_threshold_mm;
  auto fit = calib::fit_homography_ransac(points, ro);
  if (!fit) return fit.error();
  ShelfFit out;
  out.method = "RANSAC (cv::findHomography)";
  out.points = points.size();
  out.inlier = fit->inlier;
  out.error_mm = fit->error_mm;
  out.rms_mm = 1000.0 * fit->fit.rms_error_m;
  out.max_mm = 1000.0 * fit->fit.max_error_m;
  fill_calibration(fit->fit.homography, fit->fit.points, fit->fit.rms_error_m, o, out);
  return out;
#else
  if (o.method == ShelfFitMethod::kRansac)
    return make_error(ErrorCode::kUnsupported, std::string("RANSAC fit unavailable: ") + kNoOpenCvCalib);
  auto out = fit_dlt(points, o);
  if (out) {
    out->note =
        std::string("no outlier rejection: ") + kNoOpenCvCalib + ", so the fit is the Eigen DLT over every point";
  }
  return out;
#endif
}

std::string describe(const ShelfFit& fit, std::span<const std::string> labels) {
  std::size_t inliers = 0;
  for (bool b : fit.inlier) inliers += b ? 1 : 0;
  std::string s = fmt::format("shelf fit: {}, {} of {} points inliers\n", fit.method, inliers, fit.points);
  if (!fit.note.empty()) s += "  note: " + fit.note + "\n";
  for (std::size_t i = 0; i < fit.inlier.size(); ++i) {
    if (fit.inlier[i]) continue;
    const std::string name = i < labels.size() ? labels[i] : fmt::format("point {}", i);
    s += fmt::format("  rejected {}: {:.1f} mm from the fit\n", name, fit.error_mm[i]);
  }
  s += fmt::format("  reprojection error over the inliers: rms {:.2f} mm, max {:.2f} mm\n", fit.rms_mm, fit.max_mm);
  return s;
}

Result<std::vector<calib::Correspondence>> board_points(const image::RgbImage& shelf, const calib::BoardLayout& layout,
                                                        std::string& summary) {
#ifdef GRASP_HAVE_CALIB_CV
  auto d = calib::detect_board(shelf, layout);
  if (!d) return d.error();
  const auto ids = [](const std::vector<int>& v) {
    std::string s;
    for (int id : v) {
      if (!s.empty()) s += ' ';
      s += std::to_string(id);
    }
    return s.empty() ? std::string("none") : s;
  };
  summary =
      fmt::format("board: {} of {} markers found (missing: {}; not on the board: {}), {} points\n", d->found_ids.size(),
                  layout.markers.size(), ids(d->missing_ids), ids(d->unknown_ids), d->points.size());
  return d->points;
#else
  (void)shelf;
  (void)layout;
  summary.clear();
  return make_error(ErrorCode::kUnsupported, std::string("marker-board calibration unavailable: ") + kNoOpenCvCalib +
                                                 "; calibrate from jogged points (--points FILE) instead");
#endif
}

}  // namespace grasp::app
