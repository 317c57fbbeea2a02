#pragma once
// Checking a goal state that came from outside (an LLM reply): the JSON Schema it was
// constrained by, the paper's box normalization, the C++ range checks and the workspace.

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "grasp/proto/goal.hpp"

namespace grasp::planner {

// A reply's content is at most this long and nests at most this deep (a goal state nests 6
// deep: groups, a group, its region, boxes, a box); longer or deeper is refused unparsed.
inline constexpr std::size_t kMaxReplyContentBytes = 256u << 10;
inline constexpr std::size_t kMaxReplyDepth = 32;

// The longest prefix of s of at most max_bytes that does not cut a UTF-8 sequence, so an
// excerpt in an error message (and in the repair prompt, which is JSON) stays valid UTF-8.
std::string utf8_prefix(std::string_view s, std::size_t max_bytes);

// An excerpt of text that came from outside, for an error message: at most max_bytes, never
// cutting a character, and with every byte that is not part of a valid UTF-8 sequence replaced by
// '?' (a reply or HTTP body may hold any bytes; the message is printed, logged and quoted as JSON).
std::string utf8_excerpt(std::string_view s, std::size_t max_bytes);

// How deep the arrays and objects of JSON text nest (strings skipped), without parsing it.
std::size_t json_nesting_depth(std::string_view text);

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

// The whole pipeline for a model's reply text: size and depth limits, parse, schema, normalize pixel boxes (paper:
// divide by the global maxima when any coordinate exceeds 1), take the instruction and the
// workspace from us (the model only proposes groups), range checks, validate_goal.
Result<GoalState> goal_from_reply(std::string_view content, std::string_view instruction,
                                  const WorkspaceLayout& layout);

}  // namespace grasp::planner
