#pragma once
// Goal state: what the planner (LLM or embedded compiler) produces and what the
// firmware executes and the host scores against. JSON Schema: proto/schema/goal_state.schema.json.
// Owner: planner. to_json/goal_state_from_json and the schema are kept in sync by
// tests/unit/proto/goal_test.cpp.

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp {

// The constraint set phi of the paper: a group's objects must have their centre inside
// these bounds, in shelf-image normalized coordinates. For a region made of several
// cells (e.g. "top and bottom shelves") this is the bounding rectangle of its boxes;
// the boxes themselves are exact.
struct Bounds {
  double x_min = 0.0;
  double x_max = 1.0;
  double y_min = 0.0;
  double y_max = 1.0;
  [[nodiscard]] bool contains(double x, double y) const noexcept {
    return x >= x_min && x <= x_max && y >= y_min && y <= y_max;
  }
  friend bool operator==(const Bounds&, const Bounds&) = default;
};

struct Region {
  std::string name;        // e.g. "top shelf", "bottom two shelves, left side"
  std::vector<Box> boxes;  // target boxes, [cx,cy,w,h] normalized to the shelf image
  Bounds bounds;           // phi
  friend bool operator==(const Region&, const Region&) = default;
};

// Canonical singular lowercase words ("blue", "metal", "round", "small", "cup").
struct Attributes {
  std::vector<std::string> colours;
  std::vector<std::string> materials;
  std::vector<std::string> shapes;
  std::vector<std::string> sizes;
  std::vector<std::string> categories;
  friend bool operator==(const Attributes&, const Attributes&) = default;
  [[nodiscard]] bool empty() const noexcept {
    return colours.empty() && materials.empty() && shapes.empty() && sizes.empty() && categories.empty();
  }
};

struct Group {
  std::string query;  // the detector phrase, e.g. "blue objects"
  Attributes attributes;
  // Detector phrases whose objects do NOT belong to this group even though `query`
  // matches them: "everything else" excludes the other groups' queries, "cups except
  // the red ones" excludes "red cups". Empty for most groups.
  std::vector<std::string> exclude;
  Region region;
  friend bool operator==(const Group&, const Group&) = default;
};

struct ShelfBand {
  std::string name;    // "top", "middle", "bottom"
  double y_min = 0.0;  // band in shelf-image normalized coordinates
  double y_max = 1.0;
  friend bool operator==(const ShelfBand&, const ShelfBand&) = default;
};

struct WorkspaceLayout {
  std::vector<ShelfBand> shelves;  // ordered top to bottom, not overlapping
  double x_min = 0.0;              // horizontal extent of the shelf unit in the image
  double x_max = 1.0;
  double centre_fraction = 0.2;  // width of the central column, as a fraction of x_max - x_min
  bool exact_halves = false;     // left/right as exact halves instead of excluding the centre
  double margin = 0.02;          // target boxes are inset by this much (normalized) inside their cell
  friend bool operator==(const WorkspaceLayout&, const WorkspaceLayout&) = default;
};

// Three equal shelves (top, middle, bottom) over the full image, paper defaults otherwise.
WorkspaceLayout default_workspace();

struct GoalState {
  std::string instruction;
  WorkspaceLayout workspace;
  std::vector<Group> groups;
  friend bool operator==(const GoalState&, const GoalState&) = default;
};

// Bounds on peer input, checked by goal_state_from_json (memory stays bounded).
inline constexpr std::size_t kMaxInstructionChars = 4096;
inline constexpr std::size_t kMaxTextChars = 256;  // query, names, attribute words
inline constexpr std::size_t kMaxGroups = 32;
inline constexpr std::size_t kMaxBoxesPerRegion = 16;
inline constexpr std::size_t kMaxShelves = 16;
inline constexpr std::size_t kMaxWordsPerList = 16;  // per attribute list and exclude

// Every group's query fits the wire's label limit (kMaxLabelLength, scene.hpp): a query is the
// label of its detections, and a longer one would make every Detections message that answers it
// unreadable on the robot. goal_state_from_json checks this, and so do the planners and the host
// before sending a Task. Error (kTooLarge): "group 2 query: 143 bytes, the wire allows 128".
Status check_label_limits(const GoalState& goal);

// Serialization. from_json validates types and ranges and rejects unknown fields; the
// error names the field (e.g. "groups[1].region.boxes[0][2]: must be in [0,1], got 1.7").
nlohmann::json to_json(const GoalState& goal);
Result<GoalState> goal_state_from_json(const nlohmann::json& j);

// Paper, Method B.2: if any box coordinate (corner form) exceeds 1, divide every x by the
// global maximum x and every y by the global maximum y. Returns true if it rescaled.
// Boxes with non-positive maxima are left alone.
bool normalize_boxes(std::vector<Box>& boxes);
// The same rule over all of a goal's boxes at once (one global maximum per axis); the
// bounds phi are scaled with the same factors so they stay consistent with the boxes.
bool normalize_goal_boxes(GoalState& goal);

}  // namespace grasp
