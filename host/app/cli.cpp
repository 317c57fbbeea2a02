#include "cli.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"

#ifndef GRASP_VERSION
#define GRASP_VERSION "0.0.0"
#endif

namespace grasp::host {

int run_verb(const std::string& name, const CommandRunner& run) {
  try {
    return run();
  } catch (const std::exception& e) {
    std::cerr << "grasp-host " << name << ": internal error: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "grasp-host " << name << ": internal error: unknown exception\n";
  }
  return kExitError;
}

int run_cli(int argc, const char* const* argv) {
  CLI::App app{"grasp-host: GroundingDINO perception, goal planning and the robot link server"};
  app.set_version_flag("--version", std::string("grasp-host ") + GRASP_VERSION);
  app.require_subcommand(1);

  std::vector<std::pair<CLI::App*, CommandRunner>> verbs;
  auto add = [&](CommandRunner (*adder)(CLI::App&)) {
    const auto before = app.get_subcommands({}).size();
    CommandRunner run = adder(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) verbs.emplace_back(subs.back(), std::move(run));
  };
  add(&add_check_config_command);
  add(&add_detect_command);
  add(&add_keys_command);
  add(&add_plan_command);
  add(&add_replay_command);
  add(&add_serve_command);
  add(&add_task_command);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  for (auto& [sub, run] : verbs) {
    if (sub->parsed()) return run_verb(sub->get_name(), run);
  }
  return kExitUsage;
}

}  // namespace grasp::host
