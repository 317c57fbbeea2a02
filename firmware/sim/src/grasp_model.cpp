#include "grasp/sim/grasp_model.hpp"

#include <cmath>

namespace grasp::sim {

std::string_view to_string(CaptureResult r) noexcept {
  switch (r) {
    case CaptureResult::kCaptured:
      return "captured";
    case CaptureResult::kTooLarge:
      return "too large for the jaws";
    case CaptureResult::kTooThin:
      return "too thin to grip";
    case CaptureResult::kLateral:
      return "misaligned across the jaws";
    case CaptureResult::kApproach:
      return "not between the jaws along the approach axis";
    case CaptureResult::kVertical:
      return "misaligned above/below the jaws";
  }
  return "?";
}

double extent_along(const Eigen::Matrix3d& R, const Eigen::Vector3d& extents, const Eigen::Vector3d& u) {
  double e = 0.0;
  for (int i = 0; i < 3; ++i) e += std::abs(u.dot(R.col(i))) * extents[i];
  return e;
}

CaptureCheck check_capture(const ArmGeometry& g, const Pose& claw, const ObjectSpec& spec, const Pose& object_pose,
                           double opening_m) {
  CaptureCheck c;
  const Eigen::Vector3d ext = spec.extents_m();
  const Eigen::Vector3d centre = object_pose.apply(spec.centre_m());
  c.offset_m = claw.R.transpose() * (centre - claw.t);
  // Across the jaws the true shape matters (a roll turned 45 degrees is still its diameter wide);
  // along the jaws and vertically the bounding extents are a fine tolerance test.
  c.width_m = spec.width_along_m(object_pose.R.transpose() * claw.R.col(0));
  const double ey = extent_along(object_pose.R, ext, claw.R.col(1));
  const double ez = extent_along(object_pose.R, ext, claw.R.col(2));
  const double open = std::min(opening_m, g.max_opening_m);
  // Position along the jaws first (is the object at the jaws at all?), then size, then
  // the lateral fit, so the reason names the first thing a person would fix.
  if (std::abs(c.offset_m.y()) > 0.5 * g.jaw_length_m + 0.5 * ey - 0.01)
    c.result = CaptureResult::kApproach;
  else if (std::abs(c.offset_m.z()) > 0.5 * g.jaw_thickness_m + 0.5 * ez - 0.004)
    c.result = CaptureResult::kVertical;
  else if (c.width_m > open)
    c.result = CaptureResult::kTooLarge;
  else if (c.width_m < g.min_grip_m)
    c.result = CaptureResult::kTooThin;
  else if (std::abs(c.offset_m.x()) + 0.5 * c.width_m > 0.5 * open + g.lateral_tolerance_m)
    c.result = CaptureResult::kLateral;
  else
    c.result = CaptureResult::kCaptured;
  return c;
}

}  // namespace grasp::sim
