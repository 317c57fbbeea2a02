// Place slots: points spread over a goal region, and their mapping to gantry positions.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "grasp/calib/place_slots.hpp"

namespace grasp::calib {
namespace {

Region two_shelves() {
  Region r;
  r.name = "bottom two shelves";
  r.boxes = {Box{0.5, 0.50, 0.4, 0.14}, Box{0.5, 0.70, 0.4, 0.14}};
  r.bounds = Bounds{0.3, 0.7, 0.43, 0.77};
  return r;
}

TEST(PlaceSlots, CentreFirstThenAlternatingBetweenBoxes) {
  const auto p = place_slot_points(two_shelves(), 3, 8);
  ASSERT_EQ(p.size(), 6u);
  // Both shelves' centres come first, so the first two objects use both boxes.
  EXPECT_NEAR(p[0].x(), 0.5, 1e-12);
  EXPECT_NEAR(p[0].y(), 0.50, 1e-12);
  EXPECT_NEAR(p[1].x(), 0.5, 1e-12);
  EXPECT_NEAR(p[1].y(), 0.70, 1e-12);
  // Then a quarter of the width to one side, in each box, then the other side.
  EXPECT_NEAR(p[2].x(), 0.4, 1e-12);
  EXPECT_NEAR(p[3].x(), 0.4, 1e-12);
  EXPECT_NEAR(p[4].x(), 0.6, 1e-12);
  EXPECT_NEAR(p[5].x(), 0.6, 1e-12);
}

TEST(PlaceSlots, NeverTheBoardBetweenTwoShelves) {
  // The bounds' centre (y 0.60) is between the two boxes: no slot may be there.
  for (const auto& uv : place_slot_points(two_shelves(), 3, 8)) {
    EXPECT_TRUE(std::fabs(uv.y() - 0.50) < 1e-12 || std::fabs(uv.y() - 0.70) < 1e-12) << uv.y();
  }
}

TEST(PlaceSlots, CappedAtMaxSlots) { EXPECT_EQ(place_slot_points(two_shelves(), 3, 4).size(), 4u); }

TEST(PlaceSlots, RegionWithoutBoxesUsesItsBounds) {
  Region r;
  r.bounds = Bounds{0.2, 0.6, 0.1, 0.3};
  const auto p = place_slot_points(r, 1, 8);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p[0].x(), 0.4, 1e-12);
  EXPECT_NEAR(p[0].y(), 0.2, 1e-12);
}

TEST(PlaceSlots, ZeroPerBoxMeansOne) { EXPECT_EQ(place_slot_points(two_shelves(), 0, 8).size(), 2u); }

ShelfCalibration scale_calibration() {
  // image (u, v) -> plane (0.5 u, 0.8 - 0.6 v): a pure affine map.
  Eigen::Matrix3d h;
  h << 0.5, 0.0, 0.0, 0.0, -0.6, 0.8, 0.0, 0.0, 1.0;
  ShelfCalibration c;
  c.shelf_to_gantry = Homography(h);
  c.fixed_m = 0.55;
  return c;
}

TEST(PlaceSlots, ToGantryMapsThePlaneAxesAndHoldsTheFixedOne) {
  const auto g = to_gantry(scale_calibration(), Eigen::Vector2d(0.4, 0.5));
  ASSERT_TRUE(g) << g.error().describe();
  EXPECT_NEAR(g->x_m, 0.2, 1e-12);
  EXPECT_NEAR(g->z_m, 0.5, 1e-12);
  EXPECT_NEAR(g->y_m, 0.55, 1e-12);
}

TEST(PlaceSlots, ToGantryRejectsAPointAtInfinityAndUnknownAxes) {
  Eigen::Matrix3d h;
  h << 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -0.5;  // w = u - 0.5: the line u = 0.5 maps to infinity
  ShelfCalibration c;
  c.shelf_to_gantry = Homography(h);
  const auto bad = to_gantry(c, Eigen::Vector2d(0.5, 0.3));
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("maps outside the gantry plane"), std::string::npos) << bad.error().message;
  ShelfCalibration d = scale_calibration();
  d.fixed_axis = "elbow";
  EXPECT_FALSE(to_gantry(d, Eigen::Vector2d(0.4, 0.5)));
}

}  // namespace
}  // namespace grasp::calib
