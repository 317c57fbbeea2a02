// grasp-host plan "<instruction>": language -> goal state, printed in words or as JSON,
// optionally drawn as a PNG.
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "grasp/planner/planner.hpp"
#include "grasp/render/render.hpp"

namespace grasp::host {
namespace {

struct PlanArgs {
  std::string instruction;
  std::string planner = "rules";
  std::string fallback;
  std::string config_path;
  std::string png_path;
  std::string background_path;
  bool json = false;
};

// The LLM planner for --planner llm, or the rule compiler instead when the LLM is not usable and
// --fallback rules is given (it catches every planner failure, a misconfigured LLM included).
// Returns an exit code when the verb must stop.
std::optional<int> make_llm(const grasp::planner::PlannerConfig& config, bool fallback,
                            grasp::planner::PlannerKind& kind, std::unique_ptr<grasp::planner::LlmPlanner>& llm) {
  using namespace grasp::planner;
  std::string unusable;
  if (config.llm.api_key.empty() && config.llm.base_url.find("api.openai.com") != std::string::npos) {
    unusable = "OPENAI_API_KEY is not set (or point GRASP_LLM_URL at a local server)";
  } else if (auto st = check_key_transport(config.llm); !st.ok()) {
    unusable = st.error().message;
  }
  if (!unusable.empty() && !fallback) {
    std::cerr << "grasp-host plan: " << unusable << '\n';
    return kExitUsage;
  }
  if (!unusable.empty()) {
    std::cerr << "grasp-host plan: LLM not usable (" << unusable << "); used the rule compiler\n";
    kind = PlannerKind::kRules;
  } else {
    llm = std::make_unique<LlmPlanner>(config.llm, config.workspace, make_curl_client());
  }
  return std::nullopt;
}

// --png: the goal state drawn (over --background when given). Returns an exit code on failure.
std::optional<int> write_goal_picture(const GoalState& goal, const PlanArgs& a) {
  render::GoalPictureOptions opts;
  cv::Mat background;
  if (!a.background_path.empty()) {
    auto bg = render::read_image(a.background_path);
    if (!bg.ok()) {
      std::cerr << "grasp-host plan: --background " << bg.error().message << '\n';
      return kExitUsage;
    }
    background = std::move(*bg);
    opts.background = &background;
  }
  auto img = render::render_goal(goal, opts);
  if (!img.ok()) {
    std::cerr << "grasp-host plan: " << img.error().message << '\n';
    return kExitError;
  }
  if (auto st = render::write_png(*img, a.png_path); !st.ok()) {
    std::cerr << "grasp-host plan: " << st.error().message << '\n';
    return kExitError;
  }
  return std::nullopt;
}

int run_plan(const PlanArgs& a) {
  using namespace grasp::planner;
  PlannerConfig config;
  if (!a.config_path.empty()) {
    auto c = load_planner_config(a.config_path);
    if (!c.ok()) {
      std::cerr << "grasp-host plan: " << c.error().message << '\n';
      return kExitUsage;
    }
    config = std::move(*c);
  }
  apply_env(config.llm, [](const char* name) { return std::getenv(name); });
  PlannerKind kind = a.planner == "llm" ? PlannerKind::kLlm : PlannerKind::kRules;
  const bool fallback = a.fallback == "rules";
  std::unique_ptr<LlmPlanner> llm;
  if (kind == PlannerKind::kLlm) {
    if (auto rc = make_llm(config, fallback, kind, llm)) return *rc;
  }
  auto outcome = plan(a.instruction, config, kind, fallback, llm.get());
  if (!outcome.ok()) {
    std::cerr << "grasp-host plan: " << outcome.error().message << '\n';
    return kExitError;
  }
  const GoalState& goal = outcome->goal;
  if (outcome->llm_error) {
    std::cerr << "grasp-host plan: LLM failed (" << outcome->llm_error->message << "); used the rule compiler\n";
  }
  if (!a.png_path.empty()) {
    if (auto rc = write_goal_picture(goal, a)) return *rc;
  }
  if (a.json) {
    std::cout << to_json(goal).dump(2) << '\n';
    return kExitOk;
  }
  std::cout << "planner: " << (outcome->used == PlannerKind::kLlm ? "llm" : "rules") << '\n';
  std::cout << "detector queries:";
  for (const auto& g : goal.groups) std::cout << " \"" << g.query << "\"";
  std::cout << '\n' << "regions:\n";
  std::cout << describe_goal(goal);
  if (!a.png_path.empty()) std::cout << "picture: " << a.png_path << '\n';
  return kExitOk;
}

}  // namespace

CommandRunner add_plan_command(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* sub = app.add_subcommand("plan", "Turn an instruction into a goal state (queries + target regions)");
  sub->add_option("instruction", args->instruction, "e.g. \"put the blue objects on the top shelf\"")->required();
  sub->add_option("--planner", args->planner, "rules (embedded compiler, default) or llm (OpenAI-compatible server)")
      ->check(CLI::IsMember({"rules", "llm"}));
  sub->add_option("--fallback", args->fallback, "rules: use the embedded compiler if the LLM fails")
      ->check(CLI::IsMember({"rules"}));
  sub->add_option("--config", args->config_path, "planner config JSON (workspace, llm, compiler)");
  sub->add_flag("--json", args->json, "print only the goal-state JSON on stdout");
  sub->add_option("--png", args->png_path, "write the goal-state picture to this PNG file");
  sub->add_option("--background", args->background_path, "draw the picture over this shelf photo");
  return [args] { return run_plan(*args); };
}

}  // namespace grasp::host
