#pragma once
// Scoring a sorting task against the simulator's ground truth: which objects belong to which
// group (ground_truth.hpp's matching rule on the catalogue metadata), and where each one ended
// up. An object of interest is placed correctly when it rests on a shelf with the centre of its
// shelf-image box inside its group's region bounds φ; anything else moved to a shelf, or any
// object on the floor, counts as misplaced. Task success = every object of interest placed
// correctly and nothing misplaced.
//
// Used by the in-process episodes and by `grasp-bench score` on the daemon run's
// --sim-result file (./grasp demo). Pure logic.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/proto/goal.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {

struct ObjectFinal {
  std::string name;  // catalogue name
  sim::Support support = sim::Support::kTable;
  std::optional<Box> shelf_box;  // its box in the shelf image, when on a shelf and visible
};

struct ObjectScore {
  std::string name;
  int group = -1;     // the goal group it belongs to, -1 = none
  std::string where;  // table | shelf | held | floor
  bool placed_correctly = false;
  bool misplaced = false;
};

struct SortScore {
  std::size_t objects_of_interest = 0;
  std::size_t placed_correctly = 0;
  std::size_t misplaced = 0;
  bool success = false;
  std::vector<ObjectScore> objects;
};

// Errors: an object name the catalogue does not know.
Result<SortScore> score_sort(const GoalState& goal, std::span<const ObjectFinal> objects);

// The `objects` array of grasp-fw's --sim-result file -> ObjectFinal records; errors name the index.
Result<std::vector<ObjectFinal>> objects_from_sim_result(const nlohmann::json& sim_result);

nlohmann::json to_json(const SortScore& score);

}  // namespace grasp::experiments
