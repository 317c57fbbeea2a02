#include "grasp/calib_cv/board_detect.hpp"

#include <algorithm>
#include <string>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace grasp::calib {
namespace {

cv::aruco::PREDEFINED_DICTIONARY_NAME dictionary_id(std::string_view name) {
  using D = cv::aruco::PREDEFINED_DICTIONARY_NAME;
  static constexpr std::pair<std::string_view, D> kIds[] = {
      {"4x4_50", cv::aruco::DICT_4X4_50},   {"4x4_100", cv::aruco::DICT_4X4_100},
      {"4x4_250", cv::aruco::DICT_4X4_250}, {"5x5_50", cv::aruco::DICT_5X5_50},
      {"5x5_100", cv::aruco::DICT_5X5_100}, {"6x6_50", cv::aruco::DICT_6X6_50},
      {"6x6_250", cv::aruco::DICT_6X6_250}, {"original", cv::aruco::DICT_ARUCO_ORIGINAL}};
  for (const auto& [n, id] : kIds)
    if (n == name) return id;
  return cv::aruco::DICT_4X4_50;
}

bool known_dictionary(std::string_view name) {
  return std::find(kArucoDictionaries.begin(), kArucoDictionaries.end(), name) != kArucoDictionaries.end();
}

// Where the diagonals TL-BR and TR-BL cross: the image of the square's centre under any homography.
cv::Point2d diagonal_centre(const std::vector<cv::Point2f>& c) {
  const cv::Point2d p(c[0]), r = cv::Point2d(c[2]) - p;
  const cv::Point2d q(c[1]), s = cv::Point2d(c[3]) - q;
  const double den = r.x * s.y - r.y * s.x;
  if (std::abs(den) < 1e-12) return (p + q + cv::Point2d(c[2]) + cv::Point2d(c[3])) * 0.25;
  const double t = ((q.x - p.x) * s.y - (q.y - p.y) * s.x) / den;
  return p + t * r;
}

}  // namespace

Result<BoardDetection> detect_board(const image::RgbImage& shelf, const BoardLayout& layout) {
  if (!shelf.valid()) return make_error(ErrorCode::kInvalidArgument, "board detection: empty or malformed image");
  if (!known_dictionary(layout.dictionary))
    return make_error(ErrorCode::kInvalidArgument, "board detection: unknown dictionary \"" + layout.dictionary + "\"");
  const cv::Mat rgb(static_cast<int>(shelf.height), static_cast<int>(shelf.width), CV_8UC3,
                    const_cast<std::uint8_t*>(shelf.pixels.data()));  // NOLINT: read only
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  const auto dict = cv::aruco::getPredefinedDictionary(dictionary_id(layout.dictionary));
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dict, corners, ids, params);

  BoardDetection out;
  const double w = shelf.width, h = shelf.height;
  auto normalized = [&](const cv::Point2d& p) { return Eigen::Vector2d(p.x / w, p.y / h); };
  for (const BoardMarker& m : layout.markers) {
    const auto it = std::find(ids.begin(), ids.end(), m.id);
    if (it == ids.end()) {
      out.missing_ids.push_back(m.id);
      continue;
    }
    out.found_ids.push_back(m.id);
    const auto& c = corners[static_cast<std::size_t>(it - ids.begin())];
    const std::vector<Eigen::Vector2d> plane = board_marker_points_m(layout, m);
    if (plane.size() == 1) {
      out.points.push_back({normalized(diagonal_centre(c)), plane[0]});
    } else {
      for (std::size_t k = 0; k < 4; ++k) out.points.push_back({normalized(cv::Point2d(c[k])), plane[k]});
    }
  }
  for (int id : ids) {
    const bool known =
        std::any_of(layout.markers.begin(), layout.markers.end(), [id](const BoardMarker& m) { return m.id == id; });
    if (!known) out.unknown_ids.push_back(id);
  }
  if (out.found_ids.empty()) {
    return make_error(ErrorCode::kNotFound, "board detection: none of the board's " +
                                                std::to_string(layout.markers.size()) + " markers (dictionary " +
                                                layout.dictionary + ") is in the image");
  }
  return out;
}

Result<image::RgbImage> draw_aruco_marker(std::string_view dictionary, int id, std::uint32_t side_px,
                                          std::uint32_t border_px) {
  if (!known_dictionary(dictionary))
    return make_error(ErrorCode::kInvalidArgument, "unknown ArUco dictionary \"" + std::string(dictionary) + "\"");
  const auto dict = cv::aruco::getPredefinedDictionary(dictionary_id(dictionary));
  if (id < 0 || id >= dict->bytesList.rows)
    return make_error(ErrorCode::kInvalidArgument,
                      "marker id " + std::to_string(id) + " is not in dictionary " + std::string(dictionary));
  if (side_px < 8) return make_error(ErrorCode::kInvalidArgument, "marker side must be at least 8 px");
  cv::Mat marker;
  cv::aruco::drawMarker(dict, id, static_cast<int>(side_px), marker, 1);
  const int b = static_cast<int>(border_px);
  cv::Mat framed;
  cv::copyMakeBorder(marker, framed, b, b, b, b, cv::BORDER_CONSTANT, cv::Scalar(255));
  image::RgbImage out;
  out.resize(static_cast<std::uint32_t>(framed.cols), static_cast<std::uint32_t>(framed.rows));
  cv::Mat dst(framed.rows, framed.cols, CV_8UC3, out.pixels.data());
  cv::cvtColor(framed, dst, cv::COLOR_GRAY2RGB);
  return out;
}

}  // namespace grasp::calib
