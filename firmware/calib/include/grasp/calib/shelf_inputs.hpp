#pragma once
// What a shelf calibration is fitted from, as the user writes it down (pure parsing, no I/O):
//
//  * Jogged points. `grasp-fw jog --record FILE` appends one JSON line per `record` command:
//      {"label": "p1", "pose": {"yaw_deg": 0, ..., "gantry_x_m": 0.1, "gantry_y_m": 0.35, ...},
//       "pulses_us": [...]}
//    The user adds where the marker in the claw is in a shelf snapshot, in pixels or normalized:
//      ..., "pixel": [412, 233]}        (needs the snapshot's size)   or   "uv": [0.64, 0.32]
//    Lines that are empty or start with '#' are skipped; a line without "pixel"/"uv" is an error
//    naming the line (the user forgot to mark it).
//
//  * A marker board (ArUco), laid on the shelf front: which dictionary, and where in the gantry
//    plane the claw is when it points at each marker's centre:
//      {"dictionary": "4x4_50", "marker_size_m": 0.04,
//       "plane_axes": ["gantry_x_m", "gantry_z_m"], "fixed_axis": "gantry_y_m", "fixed_m": 0.35,
//       "markers": [{"id": 0, "center_m": [0.10, 0.65]}, ...]}
//    With marker_size_m > 0 each marker gives its four corners (the marker's right is
//    +plane_axes[0], its up +plane_axes[1]); with 0, its centre only.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/calib/homography.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::calib {

// The dictionaries a board may use (OpenCV's predefined ArUco dictionaries, by their short name).
inline constexpr std::array<std::string_view, 8> kArucoDictionaries = {"4x4_50",  "4x4_100", "4x4_250", "5x5_50",
                                                                       "5x5_100", "6x6_50",  "6x6_250", "original"};

struct BoardMarker {
  int id = 0;
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();  // (plane_axes[0], plane_axes[1]), metres
};

struct BoardLayout {
  std::string dictionary = "4x4_50";
  double marker_size_m = 0.0;
  std::array<std::string, 2> plane_axes{"gantry_x_m", "gantry_z_m"};
  std::string fixed_axis = "gantry_y_m";
  double fixed_m = 0.0;
  std::vector<BoardMarker> markers;
};

// Errors name the key ("board.markers[2].id: must be in [0, 1023], got -1"), and duplicate ids.
Result<BoardLayout> board_layout_from_json(const nlohmann::json& j);

// The plane points of one marker: its centre, or with a size its corners in ArUco's order
// (top-left, top-right, bottom-right, bottom-left).
std::vector<Eigen::Vector2d> board_marker_points_m(const BoardLayout& layout, const BoardMarker& marker);

struct JoggedPoints {
  std::vector<Correspondence> points;  // normalized image <-> (plane_axes[0], plane_axes[1])
  std::vector<std::string> labels;     // one per point ("line N" when the line had none)
  double fixed_m = 0.0;                // mean of the fixed axis over the points
  double fixed_spread_m = 0.0;         // max - min of the fixed axis
};

// Parses a points file's text (JSON lines, above). image_w/h (pixels, > 0) convert "pixel";
// 0 means "pixel" is an error. The plane axes and the fixed axis are read from each "pose".
Result<JoggedPoints> parse_jogged_points(std::string_view text, std::uint32_t image_w, std::uint32_t image_h,
                                         const std::array<std::string, 2>& plane_axes, std::string_view fixed_axis);

}  // namespace grasp::calib
