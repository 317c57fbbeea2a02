#pragma once
// Scenarios: which objects are on the table, where, and the run's seed.
//
// Difficulty levels follow the paper's Appendix B:
//   easy   - the target alone, near the table centre (minimal occlusion);
//   medium - the target plus 2-3 objects, at least one a look-alike, and one placed
//            between the target and the arm's start position (partial occlusion);
//   hard   - the target plus 5-7 objects: every look-alike plus clutter, packed around
//            the target, two or three of them in front of it (heavy occlusion).
// generate_scenario is a pure function of its spec: the same spec gives the same scenario.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/result.hpp"
#include "grasp/sim/arm.hpp"

namespace grasp::sim {

enum class Level : std::uint8_t { kEasy, kMedium, kHard };
std::string_view to_string(Level l) noexcept;
bool parse_level(std::string_view text, Level& out) noexcept;

struct ObjectPlacement {
  std::string name;  // catalogue name (or alias)
  double x_m = 0.3;  // footprint centre on the table, world frame
  double y_m = 0.2;
  double yaw_deg = 0.0;
};

struct Scenario {
  std::uint64_t seed = 1;
  Level level = Level::kEasy;
  std::string target;                    // "" for a sorting scene with no single target
  std::vector<ObjectPlacement> objects;  // objects[0] is the target when target is set
  JointState arm_start;
};

struct ScenarioSpec {
  Level level = Level::kEasy;
  std::string target;              // catalogue name; "" = no single target
  std::vector<std::string> extra;  // objects that must also be on the table (sorting sets)
  std::uint64_t seed = 1;
};

// The arm's start pose: above the front edge of the table, looking down at its centre.
JointState default_start_pose();

// Errors: an unknown object name (kNotFound), or a table too full to place everything
// without overlap (kInvalidArgument).
Result<Scenario> generate_scenario(const ScenarioSpec& spec);

// The paper's sorting scene: blue objects and metal things (plus a few others) on the table.
Result<Scenario> sorting_scenario(std::uint64_t seed);

}  // namespace grasp::sim
