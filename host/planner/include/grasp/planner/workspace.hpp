#pragma once
// The shelf unit as the shelf camera sees it, and the geometry of places on it.
// Pure functions: a Place (which shelves, which column) becomes a Region (boxes + phi).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/proto/goal.hpp"

namespace grasp::planner {

// Horizontal part of a shelf. kLeft/kRight exclude the central column unless the layout
// asks for exact halves (paper, Appendix A); kLeftHalf/kRightHalf are always exact halves
// because the user said "half".
enum class Column : std::uint8_t { kAll, kLeft, kRight, kCentre, kLeftHalf, kRightHalf };

// Vertical halves of the whole unit ("top half"), independent of shelf bands.
enum class VerticalHalf : std::uint8_t { kNone, kTop, kBottom };

struct Place {
  std::uint32_t shelves = 0;  // bit i = shelf i (0 = top); 0 with a vertical half
  Column column = Column::kAll;
  VerticalHalf half = VerticalHalf::kNone;
  bool corner = false;  // named as a corner ("top left corner")
  friend bool operator==(const Place&, const Place&) = default;
};

inline constexpr std::size_t kMaxShelvesInMask = 32;

struct Span {
  double lo = 0.0;
  double hi = 1.0;
};

// Normalized x extent of a column over the layout's [x_min, x_max].
Span column_span(const WorkspaceLayout& layout, Column column);

// Boxes (one per shelf cell, inset by layout.margin) and phi (the bounding rectangle of
// the cells, not inset), named in words ("left side of the bottom two shelves").
Region make_region(const WorkspaceLayout& layout, std::span<const Place> places);

// "top shelf", "bottom two shelves", "top and bottom shelves", "all shelves".
std::string describe_shelves(const WorkspaceLayout& layout, std::uint32_t mask);
std::string describe_place(const WorkspaceLayout& layout, const Place& place);

// Workspace config, validated. Keys (all optional, defaults from default_workspace()):
//   "shelves": N (equal bands between "y_min" and "y_max") or [{"name","y_min","y_max"}, ...]
//   "y_min", "y_max" (only with a count), "x_min", "x_max", "centre_fraction", "exact_halves", "margin".
// Errors name the key and the allowed range ("workspace.shelves: must be in [1, 16], got 0").
Result<WorkspaceLayout> workspace_from_config(const nlohmann::json& config);

}  // namespace grasp::planner
