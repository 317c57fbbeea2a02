#pragma once
// Goal state: what the planner (LLM or embedded compiler) produces and what the
// firmware executes and the host scores against. JSON Schema: proto/schema/goal_state.schema.json.
// OWNER: planner work (issue 5) may extend these structs; keep to_json/from_json in sync.

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp {

// The constraint set phi of the paper: a group's objects must have their centre inside
// these bounds, in shelf-image normalized coordinates.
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
  std::string name;           // e.g. "top shelf", "bottom two shelves, left"
  std::vector<Box> boxes;     // target boxes, [cx,cy,w,h] normalized to the shelf image
  Bounds bounds;              // phi
  friend bool operator==(const Region&, const Region&) = default;
};

struct Attributes {
  std::vector<std::string> colours;
  std::vector<std::string> materials;
  std::vector<std::string> shapes;
  std::vector<std::string> sizes;
  std::vector<std::string> categories;
  friend bool operator==(const Attributes&, const Attributes&) = default;
};

struct Group {
  std::string query;          // the detector phrase, e.g. "blue objects"
  Attributes attributes;
  Region region;
  friend bool operator==(const Group&, const Group&) = default;
};

struct ShelfBand {
  std::string name;           // "top", "middle", "bottom"
  double y_min = 0.0;         // band in shelf-image normalized coordinates
  double y_max = 1.0;
  friend bool operator==(const ShelfBand&, const ShelfBand&) = default;
};

struct WorkspaceLayout {
  std::vector<ShelfBand> shelves;   // ordered top to bottom
  double x_min = 0.0;               // horizontal extent of the shelf unit in the image
  double x_max = 1.0;
  double centre_fraction = 0.2;     // width of the excluded central column for left/right
  bool exact_halves = false;        // left/right as exact halves instead of excluding the centre
  friend bool operator==(const WorkspaceLayout&, const WorkspaceLayout&) = default;
};

struct GoalState {
  std::string instruction;
  WorkspaceLayout workspace;
  std::vector<Group> groups;
  friend bool operator==(const GoalState&, const GoalState&) = default;
};

// Serialization. from_json validates types and ranges; the error names the field
// (e.g. "groups[1].region.boxes[0][2]: must be in [0,1], got 1.7").
nlohmann::json to_json(const GoalState& goal);
Result<GoalState> goal_state_from_json(const nlohmann::json& j);

}  // namespace grasp
