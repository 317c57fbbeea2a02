#pragma once
// An ArUco marker board in a shelf snapshot -> image <-> gantry-plane correspondences.
//
// cv::aruco::detectMarkers finds the markers of the layout's dictionary; each one the layout
// knows gives its centre (the intersection of its diagonals, which perspective keeps) or, with
// the layout's marker_size_m, its four corners, paired with their plane positions
// (calib::board_marker_points_m). Markers the layout does not list are reported, not used.
//
// Calibration time only (allocates). No I/O: the caller decodes the snapshot.

#include <cstdint>
#include <vector>

#include "grasp/calib/homography.hpp"
#include "grasp/calib/shelf_inputs.hpp"
#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::calib {

struct BoardDetection {
  std::vector<Correspondence> points;  // normalized image <-> plane, metres
  std::vector<int> found_ids;          // layout markers detected
  std::vector<int> missing_ids;        // layout markers not detected
  std::vector<int> unknown_ids;        // detected, not in the layout
};

// Errors: an invalid image; no layout marker detected (kNotFound, naming the dictionary).
Result<BoardDetection> detect_board(const image::RgbImage& shelf, const BoardLayout& layout);

// A marker of `dictionary` as a side_px x side_px RGB image (black on white, with a white border
// of border_px), for tests and the simulator's rendered board.
Result<image::RgbImage> draw_aruco_marker(std::string_view dictionary, int id, std::uint32_t side_px,
                                          std::uint32_t border_px = 0);

}  // namespace grasp::calib
