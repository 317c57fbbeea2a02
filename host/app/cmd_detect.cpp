#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"

namespace grasp::host {

// Placeholder until the detect verb lands; it exits non-zero so nothing mistakes it for working.
CommandRunner add_detect_command(CLI::App& app) {
  app.add_subcommand("detect", "(detect: not built yet)");
  return [] {
    std::cerr << "grasp-host detect: not built yet\n";
    return kExitError;
  };
}

}  // namespace grasp::host
