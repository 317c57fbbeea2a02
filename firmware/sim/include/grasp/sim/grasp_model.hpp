#pragma once
// The grasp model: is an object between the claw's jaws, and can the jaws hold it?
//
// The capture region lives in the claw frame C (x = jaw closing axis, y = approach,
// z = claw up; origin at the jaw midpoint; see arm.hpp). With d the object's centre in C
// and w, e_y, e_z its extents along C's axes (of its oriented bounding box):
// checked in this order (the first failure is the reason):
//   approach    |d.y| > jaw_length/2 + e_y/2 - 1 cm              (less than 1 cm of jaw overlap)
//   vertical    |d.z| > jaw_thickness/2 + e_z/2 - 4 mm
//   too large   w > opening the jaws had when they started closing (or > max opening)
//   too thin    w < min_grip_m (slips through the closed jaws)
//   lateral     |d.x| + w/2 > opening/2 + lateral_tolerance_m   (a jaw lands on the object)
// Otherwise the object is captured when the closing jaws reach width w.

#include <cstdint>
#include <string_view>

#include "grasp/sim/arm.hpp"
#include "grasp/sim/geometry.hpp"
#include "grasp/sim/objects.hpp"

namespace grasp::sim {

enum class CaptureResult : std::uint8_t { kCaptured, kTooLarge, kTooThin, kLateral, kApproach, kVertical };
std::string_view to_string(CaptureResult r) noexcept;

struct CaptureCheck {
  CaptureResult result = CaptureResult::kLateral;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  // object centre in the claw frame
  double width_m = 0.0;                                // extent along the jaw axis
  [[nodiscard]] bool captured() const noexcept { return result == CaptureResult::kCaptured; }
};

// `object_pose` maps the object frame to the world; `opening_m` is the jaw gap when closing began.
CaptureCheck check_capture(const ArmGeometry& g, const Pose& claw, const ObjectSpec& spec, const Pose& object_pose,
                           double opening_m);

// Extent of a box with full sizes `extents` and orientation R along the unit world axis u.
double extent_along(const Eigen::Matrix3d& R, const Eigen::Vector3d& extents, const Eigen::Vector3d& u);

}  // namespace grasp::sim
