#pragma once
// Scene vocabulary shared by firmware and host: boxes and detections.
// All box coordinates are normalized image coordinates in [0,1], (0,0) top-left.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace grasp {

// Centre format [cx, cy, w, h], normalized to the image the box was measured in.
struct Box {
  double cx = 0.5;
  double cy = 0.5;
  double w = 0.0;
  double h = 0.0;

  [[nodiscard]] double x_min() const noexcept { return cx - w / 2; }
  [[nodiscard]] double x_max() const noexcept { return cx + w / 2; }
  [[nodiscard]] double y_min() const noexcept { return cy - h / 2; }
  [[nodiscard]] double y_max() const noexcept { return cy + h / 2; }
  [[nodiscard]] double area() const noexcept { return w * h; }
  friend bool operator==(const Box&, const Box&) = default;
};

// The wire's limit on a detection label, in bytes: the one limit every side checks against. A
// label is a group's query (below), so a goal whose query is longer could never be answered:
// goal_state_from_json, the planner and the host refuse such a query (check_label_limits, goal.hpp)
// and the Detections parser refuses such a label.
inline constexpr std::size_t kMaxLabelLength = 128;

// One open-vocabulary detection. `label` is always one of the queries sent to the
// detector (the paper relies on GroundingDINO being restrictable to the query set).
struct Detection {
  std::string label;
  Box box;
  double logit = 0.0;  // confidence in [0,1]
  friend bool operator==(const Detection&, const Detection&) = default;
};

enum class CameraId : std::uint8_t { kEffector = 0, kShelf = 1 };

std::string_view to_string(CameraId id) noexcept;
bool parse_camera_id(std::string_view text, CameraId& out) noexcept;

}  // namespace grasp
