#pragma once
// Where a goal group's objects are put down: points spread over the group's region in the shelf
// image, mapped to gantry positions through the shelf calibration.
//
// One place point per group (the region's centre) drops every object on the same spot: the second
// lands on the first, and on a region that spans two shelves ("the bottom two shelves") the centre
// of the bounds is the board between them. Slots sit inside the region's boxes instead: per box,
// `per_box` points across its width at its vertical centre, ordered centre-out and alternating
// between boxes, so the first objects of a group use every box and sit apart.
//
// Pure functions, no allocation beyond the returned vector (start-up / task-arrival path, not the
// RT tick).

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "grasp/calib/homography.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::calib {

// Slots across one box: 3 put objects a quarter of the box width apart (about 12 cm on the sim's
// 50 cm shelf), wider than the claw's 9 cm opening, so a released object does not land on the last.
inline constexpr std::size_t kSlotsPerBox = 3;

struct GantryPoint {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
};

// Shelf-image points (normalized) for `region`, at most `max_slots`. A region without boxes
// uses its bounds as one box. per_box = 0 is treated as 1.
std::vector<Eigen::Vector2d> place_slot_points(const Region& region, std::size_t per_box, std::size_t max_slots);

// The gantry position that puts the claw at shelf-image point `uv`: the homography gives the two
// plane axes, the fixed axis is held at fixed_m. Error (naming the point) when the point maps to
// infinity or a NaN, or the calibration names an unknown axis.
Result<GantryPoint> to_gantry(const ShelfCalibration& calibration, const Eigen::Vector2d& uv);

}  // namespace grasp::calib
