#include "grasp/planner/planner.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "grasp/planner/workspace.hpp"

namespace grasp::planner {

Result<PlannerConfig> planner_config_from_json(const nlohmann::json& in) {
  const nlohmann::json& j = (in.is_object() && in.contains("planner")) ? in["planner"] : in;
  if (!j.is_object()) return make_error(ErrorCode::kInvalidArgument, "planner config: must be an object");
  PlannerConfig c;
  for (const auto& [k, v] : j.items()) {
    if (k != "workspace" && k != "llm" && k != "compiler") {
      return make_error(ErrorCode::kInvalidArgument,
                        "planner." + k + ": unknown key (expected workspace, llm, compiler)");
    }
  }
  if (j.contains("workspace")) {
    auto w = workspace_from_config(j["workspace"]);
    if (!w.ok()) return w.error();
    c.workspace = std::move(*w);
  }
  if (j.contains("llm")) {
    auto l = llm_config_from_json(j["llm"]);
    if (!l.ok()) return l.error();
    c.llm = std::move(*l);
  }
  if (j.contains("compiler")) {
    const auto& cj = j["compiler"];
    if (!cj.is_object()) return make_error(ErrorCode::kInvalidArgument, "compiler: must be an object");
    for (const auto& [k, v] : cj.items()) {
      if (k != "extra_categories") return make_error(ErrorCode::kInvalidArgument, "compiler." + k + ": unknown key");
    }
    if (cj.contains("extra_categories")) {
      const auto& e = cj["extra_categories"];
      if (!e.is_array() || e.size() > 256) {
        return make_error(ErrorCode::kInvalidArgument,
                          "compiler.extra_categories: must be an array of at most 256 words");
      }
      for (std::size_t i = 0; i < e.size(); ++i) {
        if (!e[i].is_string() || e[i].get<std::string>().empty() || e[i].get<std::string>().size() > 64) {
          return make_error(ErrorCode::kInvalidArgument, "compiler.extra_categories[" + std::to_string(i) +
                                                             "]: must be a word of 1 to 64 characters");
        }
        c.compiler.extra_categories.push_back(e[i].get<std::string>());
      }
    }
  }
  return c;
}

Result<PlannerConfig> load_planner_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, "config " + path + ": cannot open");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, "config " + path + ": not valid JSON");
  auto c = planner_config_from_json(j);
  if (!c.ok()) return make_error(c.error().code, "config " + path + ": " + c.error().message);
  return c;
}

Result<PlanOutcome> plan(std::string_view instruction, const PlannerConfig& config, PlannerKind kind,
                         bool fallback_to_rules, LlmPlanner* llm) {
  PlanOutcome out;
  if (kind == PlannerKind::kLlm) {
    if (!llm) return make_error(ErrorCode::kInternal, "plan: LLM planner requested but none given");
    auto g = llm->plan(instruction);
    if (g.ok()) {
      out.goal = std::move(*g);
      out.used = PlannerKind::kLlm;
      return out;
    }
    if (!fallback_to_rules) return g.error();
    out.llm_error = g.error();
  }
  auto g = compile_instruction(instruction, config.workspace, config.compiler);
  if (!g.ok()) {
    if (out.llm_error) {
      return make_error(g.error().code, "LLM failed (" + out.llm_error->message +
                                            ") and the rule compiler failed: " + g.error().message);
    }
    return g.error();
  }
  out.goal = std::move(*g);
  out.used = PlannerKind::kRules;
  return out;
}

std::string describe_goal(const GoalState& goal) {
  std::ostringstream os;
  char buf[96];
  for (const auto& g : goal.groups) {
    const auto& b = g.region.bounds;
    std::snprintf(buf, sizeof buf, " (x %.2f-%.2f, y %.2f-%.2f)", b.x_min, b.x_max, b.y_min, b.y_max);
    os << g.query << " -> " << g.region.name << buf;
    if (!g.exclude.empty()) {
      os << ", except";
      for (std::size_t i = 0; i < g.exclude.size(); ++i) os << (i ? ", " : " ") << g.exclude[i];
    }
    os << '\n';
  }
  return os.str();
}

}  // namespace grasp::planner
