#pragma once
// The grasp-host CLI verbs. Each verb lives in its own cmd_<verb>.cpp, adds its CLI11
// subcommand and returns the function main() runs once that subcommand is parsed.
// Exit codes (documented in README): 0 ok, 1 runtime error, 2 usage/config error.

#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace grasp::host {

using CommandRunner = std::function<int()>;

inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;
inline constexpr int kExitUsage = 2;

CommandRunner add_check_config_command(CLI::App& app);
CommandRunner add_detect_command(CLI::App& app);
CommandRunner add_keys_command(CLI::App& app);
CommandRunner add_plan_command(CLI::App& app);
CommandRunner add_replay_command(CLI::App& app);
CommandRunner add_serve_command(CLI::App& app);
CommandRunner add_task_command(CLI::App& app);

// Runs a verb so that no exception leaves it: whatever a library throws is printed as
// "grasp-host <name>: internal error: ..." on stderr and returns kExitError.
int run_verb(const std::string& name, const CommandRunner& run);

}  // namespace grasp::host
