#include "grasp/calib_cv/robust_fit.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace grasp::calib {

Result<RobustFit> fit_homography_ransac(std::span<const Correspondence> points, const RansacOptions& options) {
  // The plain fit's checks (count, finiteness, degenerate sets) with its wording; RANSAC on a
  // degenerate set would return some H rather than say why.
  if (auto plain = fit_homography(points); !plain) return plain.error();

  std::vector<cv::Point2d> src, dst;
  src.reserve(points.size());
  dst.reserve(points.size());
  for (const auto& c : points) {
    src.emplace_back(c.image.x(), c.image.y());
    dst.emplace_back(1000.0 * c.plane_m.x(), 1000.0 * c.plane_m.y());
  }
  cv::Mat mask;
  const cv::Mat h_mm =
      cv::findHomography(src, dst, cv::RANSAC, options.threshold_mm, mask, options.max_iterations, options.confidence);
  if (h_mm.empty() || h_mm.rows != 3 || h_mm.cols != 3) {
    return make_error(ErrorCode::kInvalidArgument, "RANSAC found no homography with at least 4 inliers within " +
                                                       std::to_string(options.threshold_mm) + " mm");
  }
  Eigen::Matrix3d h;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) h(r, c) = h_mm.at<double>(r, c) * (r < 2 ? 1e-3 : 1.0);

  RobustFit out;
  out.fit.homography = Homography(h);
  out.inlier.resize(points.size());
  out.error_mm.resize(points.size());
  std::vector<Correspondence> inliers;
  for (std::size_t i = 0; i < points.size(); ++i) {
    out.inlier[i] = mask.at<unsigned char>(static_cast<int>(i)) != 0;
    const double d = (out.fit.homography.apply(points[i].image) - points[i].plane_m).norm();
    out.error_mm[i] = std::isfinite(d) ? 1000.0 * d : HUGE_VAL;
    if (out.inlier[i]) inliers.push_back(points[i]);
  }
  if (inliers.size() < 4) {
    return make_error(ErrorCode::kInvalidArgument,
                      "RANSAC kept only " + std::to_string(inliers.size()) + " inliers; a homography needs at least 4");
  }
  const ReprojectionError e = reprojection_error(out.fit.homography, inliers);
  out.fit.rms_error_m = e.rms_m;
  out.fit.max_error_m = e.max_m;
  out.fit.points = inliers.size();
  return out;
}

}  // namespace grasp::calib
