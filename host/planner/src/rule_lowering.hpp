#pragma once
// The rule compiler's second half: the parser's tree (rule_parser.hpp) + the workspace ->
// GoalState. Pure. Internal to planner/; compile_instruction() composes parser and lowering.

#include "grasp/planner/rule_parser.hpp"
#include "grasp/proto/goal.hpp"

namespace grasp::planner::rules {

// The layout must have at least one shelf.
Status check_layout(const WorkspaceLayout& layout);

// Groups with their detector queries, attributes, exclusions and regions. A failed parse
// (parsed.error) is returned as is, unless a destination read before it names a shelf the
// workspace does not have: that error comes first, as it comes first in the text.
Result<GoalState> lower_instruction(const ParsedInstruction& parsed, const WorkspaceLayout& layout);

}  // namespace grasp::planner::rules
