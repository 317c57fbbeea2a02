#include "grasp/calib/shelf_inputs.hpp"

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace grasp::calib {
namespace {

using nlohmann::json;

const std::array<std::string, 2> kAxes{"gantry_x_m", "gantry_z_m"};

std::string pose_line(double x, double y, double z, const std::string& mark) {
  return R"({"label": "p", "pose": {"yaw_deg": 0, "gantry_x_m": )" + std::to_string(x) + R"(, "gantry_y_m": )" +
         std::to_string(y) + R"(, "gantry_z_m": )" + std::to_string(z) + "}, " + mark + "}";
}

TEST(JoggedPoints, PixelsAreNormalizedByTheSnapshotSizeAndTheDepthIsAveraged) {
  const std::string text = "# jogged on the shelf front\n" + pose_line(0.1, 0.35, 0.3, R"("pixel": [320, 120])") +
                           "\n\n" + pose_line(0.2, 0.36, 0.4, R"("uv": [0.25, 0.75])") + "\n";
  auto r = parse_jogged_points(text, 640, 480, kAxes, "gantry_y_m");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->points.size(), 2u);
  EXPECT_DOUBLE_EQ(r->points[0].image.x(), 0.5);
  EXPECT_DOUBLE_EQ(r->points[0].image.y(), 0.25);
  EXPECT_DOUBLE_EQ(r->points[0].plane_m.x(), 0.1);
  EXPECT_DOUBLE_EQ(r->points[0].plane_m.y(), 0.3);
  EXPECT_DOUBLE_EQ(r->points[1].image.y(), 0.75);
  EXPECT_NEAR(r->fixed_m, 0.355, 1e-12);
  EXPECT_NEAR(r->fixed_spread_m, 0.01, 1e-12);
  EXPECT_EQ(r->labels[0], "p");
}

TEST(JoggedPoints, AnUnmarkedLineIsNamed) {
  auto r =
      parse_jogged_points(pose_line(0.1, 0.35, 0.3, R"("pulses_us": [1500])") + "\n", 640, 480, kAxes, "gantry_y_m");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message,
            "line 1.pixel: required: mark where the marker is in the shelf snapshot (\"pixel\": [u, v] or \"uv\": [u, "
            "v])");
}

TEST(JoggedPoints, PixelsOutsideTheImageOrWithoutASizeAreRejected) {
  const std::string line = pose_line(0.1, 0.35, 0.3, R"("pixel": [700, 10])") + "\n";
  auto outside = parse_jogged_points(line, 640, 480, kAxes, "gantry_y_m");
  ASSERT_FALSE(outside.ok());
  EXPECT_EQ(outside.error().message, "line 1.pixel: must be inside the 640x480 image, got [700, 10]");
  auto no_size = parse_jogged_points(line, 0, 0, kAxes, "gantry_y_m");
  ASSERT_FALSE(no_size.ok());
  EXPECT_NE(no_size.error().message.find("--image-size"), std::string::npos);
}

TEST(JoggedPoints, NotJsonAndAMissingAxisAreNamedByLine) {
  auto bad = parse_jogged_points("{\"pose\": {}}\nnope\n", 640, 480, kAxes, "gantry_y_m");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "line 1.pose.gantry_x_m: required (a number, metres)");
  auto worse = parse_jogged_points("nope\n", 640, 480, kAxes, "gantry_y_m");
  ASSERT_FALSE(worse.ok());
  EXPECT_EQ(worse.error().message, "line 1: must be one JSON object per line");
}

json board_json() {
  return {{"dictionary", "4x4_50"},
          {"marker_size_m", 0.04},
          {"fixed_m", 0.35},
          {"markers", {{{"id", 3}, {"center_m", {0.1, 0.6}}}, {{"id", 7}, {"center_m", {0.3, 0.4}}}}}};
}

TEST(BoardLayout, ParsesMarkersAndGivesCornersInArucoOrder) {
  auto b = board_layout_from_json(board_json());
  ASSERT_TRUE(b.ok()) << b.error().describe();
  ASSERT_EQ(b->markers.size(), 2u);
  EXPECT_EQ(b->markers[1].id, 7);
  EXPECT_EQ(b->plane_axes[1], "gantry_z_m");
  const auto c = board_marker_points_m(*b, b->markers[0]);
  ASSERT_EQ(c.size(), 4u);
  // top-left, top-right, bottom-right, bottom-left: right is +x, up is +z.
  EXPECT_NEAR(c[0].x(), 0.08, 1e-12);
  EXPECT_NEAR(c[0].y(), 0.62, 1e-12);
  EXPECT_NEAR(c[2].x(), 0.12, 1e-12);
  EXPECT_NEAR(c[2].y(), 0.58, 1e-12);
  b->marker_size_m = 0.0;
  EXPECT_EQ(board_marker_points_m(*b, b->markers[0]).size(), 1u);
}

TEST(BoardLayout, RejectionsNameTheKey) {
  auto dup = board_json();
  dup["markers"][1]["id"] = 3;
  auto r = board_layout_from_json(dup);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "board.markers[1].id: must be unique, got 3 twice");
  auto dict = board_json();
  dict["dictionary"] = "9x9";
  EXPECT_EQ(board_layout_from_json(dict).error().message,
            "board.dictionary: must be one of 4x4_50, 4x4_100, 4x4_250, 5x5_50, 5x5_100, 6x6_50, 6x6_250, original, "
            "got \"9x9\"");
  auto no_depth = board_json();
  no_depth.erase("fixed_m");
  EXPECT_EQ(board_layout_from_json(no_depth).error().message, "board.fixed_m: required");
}

}  // namespace
}  // namespace grasp::calib
