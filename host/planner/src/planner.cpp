#include "grasp/planner/planner.hpp"

#include <cstdio>
#include <exception>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "grasp/planner/workspace.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::planner {

Result<PlannerConfig> planner_config_from_json(const nlohmann::json& in) {
  const bool nested = in.is_object() && in.contains("planner");
  const nlohmann::json& j = nested ? in["planner"] : in;
  const std::string prefix = nested ? "planner" : "";
  // workspace_from_config and llm_config_from_json name their own section; prefix it here.
  const auto under = [&prefix](const Error& e) {
    return prefix.empty() ? e : make_error(e.code, prefix + "." + e.message);
  };
  PlannerConfig c;
  session::JsonSection s(j, prefix, {"workspace", "llm", "compiler"});
  session::JsonSection compiler = s.section("compiler", {"extra_categories"});
  if (const auto* e = compiler.array("extra_categories", 0, 256, "words")) {
    for (std::size_t i = 0; i < e->size() && s.ok(); ++i) {
      const auto& v = (*e)[i];
      const std::string p = compiler.path("extra_categories") + "[" + std::to_string(i) + "]";
      if (!v.is_string()) {
        s.fail_at(p, "must be a string, got " + session::show_json(v));
      } else if (v.get_ref<const std::string&>().empty()) {
        s.fail_at(p, "must not be empty");
      } else if (v.get_ref<const std::string&>().size() > 64) {
        s.fail_at(p, "must be at most 64 characters, got " + std::to_string(v.get_ref<const std::string&>().size()));
      } else {
        c.compiler.extra_categories.push_back(v.get<std::string>());
      }
    }
  }
  if (auto st = s.status(); !st) return st.error();
  if (const auto* w = s.get("workspace")) {
    auto layout = workspace_from_config(*w);
    if (!layout.ok()) return under(layout.error());
    c.workspace = std::move(*layout);
  }
  if (const auto* l = s.get("llm")) {
    auto llm = llm_config_from_json(*l);
    if (!llm.ok()) return under(llm.error());
    c.llm = std::move(*llm);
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

namespace {

// Whatever goes wrong in the LLM planner is its error, so --fallback rules can catch it.
Result<GoalState> plan_with_llm(LlmPlanner& llm, std::string_view instruction) {
  try {
    return llm.plan(instruction);
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kInternal, std::string("LLM planner: unexpected exception: ") + e.what());
  } catch (...) {
    return make_error(ErrorCode::kInternal, "LLM planner: unexpected exception");
  }
}

}  // namespace

Result<PlanOutcome> plan(std::string_view instruction, const PlannerConfig& config, PlannerKind kind,
                         bool fallback_to_rules, LlmPlanner* llm) {
  PlanOutcome out;
  if (kind == PlannerKind::kLlm) {
    Result<GoalState> g = make_error(ErrorCode::kInternal, "plan: LLM planner requested but none given");
    if (llm) g = plan_with_llm(*llm, instruction);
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
