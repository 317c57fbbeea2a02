// grasp-host task "<instruction>" --robot NAME: plan the instruction here and hand it to a running
// `grasp-host serve`, which sends it to that robot. Exit 0: the server confirmed; 1: planning
// failed, the server is unreachable or the robot is not connected; 2: bad flags/config.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "grasp/host_link/operator_client.hpp"
#include "grasp/host_link/serve_config.hpp"
#include "grasp/planner/planner.hpp"
#include "grasp/session/psk.hpp"
#include "serve_args.hpp"

namespace grasp::host {
namespace {

struct TaskArgs {
  std::string instruction;
  std::string robot;
  std::string host = "127.0.0.1";
  int port = -1;
  std::string config_path;
  std::string psk_file;
  std::string master_key_file;
  std::string operator_key_file;
  std::string planner = "rules";
  int timeout_ms = 5000;
};

int run_task(const TaskArgs& a) {
  host_link::ServeConfig cfg;
  const std::string path = effective_config_path(a.config_path);
  if (!path.empty()) {
    auto c = host_link::load_serve_config(path);
    if (!c) {
      std::cerr << "grasp-host task: " << c.error().message << '\n';
      return kExitUsage;
    }
    cfg = std::move(*c);
  }
  host_link::OperatorOptions o;
  o.host = a.host;
  o.port = a.port >= 0 ? static_cast<std::uint16_t>(a.port) : cfg.server.port;
  o.robot = a.robot;
  o.timeout_ms = a.timeout_ms;
  // An operator holds the operator key, never a robot's.
  auto key = host_link::resolve_operator_key({a.psk_file, "", a.master_key_file, a.operator_key_file},
                                             std::getenv("GRASP_LINK_PSK"), cfg.psk_source);
  if (!key) {
    std::cerr << "grasp-host task: " << key.error().message << '\n';
    return kExitUsage;
  }
  o.psk = std::move(*key);
  if (o.psk.empty() && !cfg.server.allow_unsigned) {
    std::cerr << "grasp-host task: no operator key (--operator-key-file, --master-key-file, --psk-file, "
                 "GRASP_LINK_PSK, or link.operator_key_file / master_key_file / psk_file in --config)\n";
    return kExitUsage;
  }

  planner::PlannerConfig pc;
  if (!cfg.planner.is_null()) {
    auto c = planner::planner_config_from_json({{"planner", cfg.planner}});
    if (!c) {
      std::cerr << "grasp-host task: " << c.error().message << '\n';
      return kExitUsage;
    }
    pc = std::move(*c);
  }
  planner::apply_env(pc.llm, [](const char* name) { return std::getenv(name); });
  std::unique_ptr<planner::LlmPlanner> llm;
  if (a.planner == "llm")
    llm = std::make_unique<planner::LlmPlanner>(pc.llm, pc.workspace, planner::make_curl_client());
  auto outcome =
      planner::plan(a.instruction, pc, a.planner == "llm" ? planner::PlannerKind::kLlm : planner::PlannerKind::kRules,
                    cfg.task_fallback_rules, llm.get());
  if (!outcome) {
    std::cerr << "grasp-host task: " << outcome.error().message << '\n';
    return kExitError;
  }
  proto::TaskMsg task;
  // Distinct ids per invocation so the robot can tell a new task from a re-sent one.
  task.task_id = static_cast<std::uint32_t>(
      std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  task.goal = std::move(outcome->goal);
  if (auto s = host_link::send_operator_task(o, task); !s) {
    std::cerr << "grasp-host task: " << s.error().describe() << '\n';
    return kExitError;
  }
  std::cout << "task " << task.task_id << " sent to robot '" << a.robot << "':\n" << planner::describe_goal(task.goal);
  return kExitOk;
}

}  // namespace

CommandRunner add_task_command(CLI::App& app) {
  auto args = std::make_shared<TaskArgs>();
  CLI::App* sub = app.add_subcommand("task", "Plan an instruction and send it to a robot through a running server");
  sub->add_option("instruction", args->instruction, "e.g. \"put the blue objects on the top shelf\"")->required();
  sub->add_option("--robot", args->robot, "the robot's name (its link.robot_name)")->required();
  sub->add_option("--host", args->host, "the server's address (default 127.0.0.1)");
  sub->add_option("--port", args->port, "the server's port (default: link.port of --config, else 7700)")
      ->check(CLI::Range(1, 65535));
  sub->add_option("--config", args->config_path,
                  "host JSON config (key, port, planner; default: /etc/grasp/host.json when it exists)");
  sub->add_option("--operator-key-file", args->operator_key_file, "the operator key (grasp-host keys operator)");
  sub->add_option("--master-key-file", args->master_key_file, "derive the operator key from this master key");
  sub->add_option("--psk-file", args->psk_file,
                  "one key shared by every robot (compatibility mode; or env GRASP_LINK_PSK)");
  sub->add_option("--planner", args->planner, "rules (default) or llm")->check(CLI::IsMember({"rules", "llm"}));
  sub->add_option("--timeout-ms", args->timeout_ms, "give up after this long (default 5000)")
      ->check(CLI::Range(1, 600000));
  return [args] { return run_task(*args); };
}

}  // namespace grasp::host
