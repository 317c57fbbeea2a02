// grasp-host check-config [FILE] [--psk-file F]: reads the config exactly as `serve` does
// (load_effective_config: the same default file, flags and key resolution), then checks what
// serve would only find out later: the detector's section and the files it names, the planner
// section, and that the configured task instruction plans with the rule compiler. Prints the
// effective config (the key as its length only) and exits 0; every problem goes to stderr,
// "FILE: <message>", with exit 2. ./grasp deploy runs it before restarting the service.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "detector_setup.hpp"
#include "grasp/perception/gdino.hpp"
#include "grasp/perception/kserve_gdino.hpp"
#include "grasp/planner/planner.hpp"
#include "serve_args.hpp"

namespace grasp::host {
namespace {

namespace hl = grasp::host_link;

bool readable(const std::filesystem::path& p) {
  std::ifstream in(p);
  return static_cast<bool>(in);
}

// The problems serve would meet after the link settings, each as one message.
std::vector<std::string> deeper_checks(const hl::ServeConfig& cfg) {
  std::vector<std::string> errors;
  if (cfg.detector == "gdino") {
    auto g = perception::gdino_config_from_json(cfg.gdino.is_object() ? cfg.gdino : nlohmann::json::object());
    if (!g) {
      errors.push_back("gdino: " + g.error().message);
    } else {
      if (!readable(g->model)) errors.push_back("gdino.model: cannot read \"" + g->model.string() + "\"");
      if (!readable(g->vocab)) errors.push_back("gdino.vocab: cannot read \"" + g->vocab.string() + "\"");
    }
    if (auto plugin = find_gdino_plugin(); !plugin) errors.push_back(plugin.error().message);
  }
  if (cfg.detector == "kserve") {
    auto k = perception::kserve_config_from_json(cfg.kserve.is_object() ? cfg.kserve : nlohmann::json::object());
    if (!k) {
      errors.push_back(k.error().message);
    } else {
      if (!readable(k->vocab)) errors.push_back("kserve.vocab: cannot read \"" + k->vocab.string() + "\"");
      if (!k->token_file.empty() && !readable(k->token_file))
        errors.push_back("kserve.token_file: cannot read \"" + k->token_file + "\"");
    }
  }
  planner::PlannerConfig pc;
  if (!cfg.planner.is_null()) {
    auto c = planner::planner_config_from_json({{"planner", cfg.planner}});
    if (!c) {
      errors.push_back(c.error().message);
      return errors;
    }
    pc = std::move(*c);
  }
  // The rule compiler needs no network: a configured instruction it cannot plan is an error
  // (with the LLM planner and fallback_rules it would be serve's fallback; without, a warning
  // would not stop a broken task, so it is an error there too).
  if (!cfg.task_instruction.empty() && (cfg.task_planner == "rules" || cfg.task_fallback_rules)) {
    auto outcome = planner::plan(cfg.task_instruction, pc, planner::PlannerKind::kRules, false, nullptr);
    if (!outcome) errors.push_back("task.instruction: " + outcome.error().message);
  }
  return errors;
}

int run_check_config(const ServeArgs& a) {
  hl::ServeConfig cfg;
  if (auto rc = load_effective_config(a, "check-config", cfg)) return *rc;
  const auto errors = deeper_checks(cfg);
  const std::string where = cfg.path.empty() ? std::string("(defaults)") : cfg.path;
  if (!errors.empty()) {
    for (const auto& e : errors) std::cerr << where << ": " << e << '\n';
    std::cerr << where << ": " << errors.size() << " error(s)\n";
    return kExitUsage;
  }
  std::cout << hl::to_json(cfg).dump(2) << '\n';
  return kExitOk;
}

}  // namespace

CommandRunner add_check_config_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* sub = app.add_subcommand(
      "check-config", "validate a grasp-host serve config (every section, as serve reads it) and print it");
  sub->add_option("file", args->config_path, "JSON config (default: /etc/grasp/host.json)");
  sub->add_option("--psk-file", args->psk_file,
                  "one key shared by every robot (compatibility mode; or env GRASP_LINK_PSK)");
  sub->add_option("--master-key-file", args->master_key_file,
                  "per-robot keys: the master key they are derived from (grasp-host keys new)");
  sub->add_option("--key-dir", args->key_dir, "per-robot keys: a directory of <robot>.key files");
  sub->add_option("--operator-key-file", args->operator_key_file,
                  "the operator key (with --key-dir; overrides the one derived from the master)");
  return [args] { return run_check_config(*args); };
}

}  // namespace grasp::host
