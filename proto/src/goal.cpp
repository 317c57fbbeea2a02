#include "grasp/proto/goal.hpp"

#include <nlohmann/json.hpp>

namespace grasp {

nlohmann::json to_json(const GoalState& goal) {
  nlohmann::json j;
  j["instruction"] = goal.instruction;
  return j;
}

Result<GoalState> goal_state_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return make_error(ErrorCode::kBadJson, "goal state: must be an object");
  GoalState g;
  return g;
}

}  // namespace grasp
