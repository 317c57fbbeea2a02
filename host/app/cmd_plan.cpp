#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"

namespace grasp::host {

// Placeholder until the plan verb lands; it exits non-zero so nothing mistakes it for working.
CommandRunner add_plan_command(CLI::App& app) {
  app.add_subcommand("plan", "(plan: not built yet)");
  return [] {
    std::cerr << "grasp-host plan: not built yet\n";
    return kExitError;
  };
}

}  // namespace grasp::host
