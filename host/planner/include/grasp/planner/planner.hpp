#pragma once
// Front door of planner/: config, the choice between the embedded compiler and the LLM
// (with optional fallback), and the goal state in words.

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "grasp/planner/llm_planner.hpp"
#include "grasp/planner/rule_compiler.hpp"
#include "grasp/proto/goal.hpp"

namespace grasp::planner {

struct PlannerConfig {
  WorkspaceLayout workspace = default_workspace();
  LlmConfig llm;
  CompilerOptions compiler;
};

// {"workspace": {...}, "llm": {...}, "compiler": {"extra_categories": [...]}}, every key
// optional. A file whose top level has a "planner" object uses that object (so the daemon's
// one config file can carry the planner section).
Result<PlannerConfig> planner_config_from_json(const nlohmann::json& j);
Result<PlannerConfig> load_planner_config(const std::string& path);

enum class PlannerKind { kRules, kLlm };

struct PlanOutcome {
  GoalState goal;
  PlannerKind used = PlannerKind::kRules;
  std::optional<Error> llm_error;  // set when the LLM failed and the rules were used instead
};

// kLlm needs `llm`; with fallback_to_rules an LLM error falls back to the embedded compiler.
Result<PlanOutcome> plan(std::string_view instruction, const PlannerConfig& config, PlannerKind kind,
                         bool fallback_to_rules, LlmPlanner* llm);

// One line per group: query, place and bounds ("blue objects -> top shelf (x 0.00-1.00, y 0.00-0.33)").
std::string describe_goal(const GoalState& goal);

}  // namespace grasp::planner
