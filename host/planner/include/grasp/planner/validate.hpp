#pragma once
// Checking a goal state that came from outside (an LLM reply): the JSON Schema it was
// constrained by, the paper's box normalization, the C++ range checks and the workspace.

#include <string_view>

#include <nlohmann/json.hpp>

#include "grasp/proto/goal.hpp"

namespace grasp::planner {

// proto/schema/goal_state.schema.json, embedded at build time, parsed once.
std::string_view goal_schema_text();
const nlohmann::json& goal_schema();

// A validator for the JSON Schema subset strict mode allows: type (object, array, string,
// number, integer, boolean, null), properties, required, additionalProperties:false, items,
// enum, and local $ref into $defs. The error names the path ("groups[0].region.boxes: ...").
Status check_schema(const nlohmann::json& schema, const nlohmann::json& value);

// Geometry against the layout: at least one group, distinct queries, every box inside the
// shelf unit and with its centre inside the group's bounds phi.
Status validate_goal(const GoalState& goal, const WorkspaceLayout& layout);

// The whole pipeline for a model's reply text: parse, schema, normalize pixel boxes (paper:
// divide by the global maxima when any coordinate exceeds 1), take the instruction and the
// workspace from us (the model only proposes groups), range checks, validate_goal.
Result<GoalState> goal_from_reply(std::string_view content, std::string_view instruction,
                                  const WorkspaceLayout& layout);

}  // namespace grasp::planner
