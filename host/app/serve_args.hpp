#pragma once
// What `serve` and `check-config` share: the serve flags, and the config file with those flags
// applied over it (load_effective_config), so check-config checks exactly what serve would run.
#include <optional>
#include <string>

#include "grasp/host_link/serve_config.hpp"

namespace grasp::host {

// Read when --config is not given and the file exists (the packages install it).
inline constexpr const char* kDefaultHostConfig = "/etc/grasp/host.json";

// `given` when not empty, else kDefaultHostConfig when it exists, else "" (the defaults).
std::string effective_config_path(const std::string& given);

struct ServeArgs {
  std::string config_path;
  std::string bind;
  int port = -1;
  std::string psk_file;
  std::string key_dir;
  std::string master_key_file;
  std::string operator_key_file;
  std::string task;
  std::string planner;
  std::string detector;
  std::string model;
  std::string log_level;
  std::string port_file;  // write the bound port here (useful with --port 0)
  bool allow_unsigned = false;
  std::string report_dir;  // write the --task report here when the task ends (or at shutdown)
  std::string record_dir;  // record every robot session here as MCAP
  bool exit_after_task = false;
  double progress_period_s = 0.0;  // > 0: log the task's progress this often
};

// The config file (--config, else kDefaultHostConfig when it exists) with the flags applied over
// it, the link keys resolved last (resolve_link_keys) and the link settings validated. On an error
// prints "grasp-host VERB: <message>" to stderr and returns the exit code.
std::optional<int> load_effective_config(const ServeArgs& a, const std::string& verb, host_link::ServeConfig& cfg);

}  // namespace grasp::host
