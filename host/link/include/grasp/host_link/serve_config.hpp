#pragma once
// grasp-host's JSON config (the file `grasp-host serve --config` reads; default /etc/grasp/host.json):
//   {
//     "log_level": "info",                      trace|debug|info|warn|error|critical|off
//     "stats_interval_s": 30,                   0: never log the counters
//     "link": {"bind": "0.0.0.0", "port": 7700, "name": "grasp-host", "psk_hex": "" | "psk_file": "",
//              "allow_unsigned": false, "max_sessions": 16, "heartbeat_period_ms": 200,
//              "heartbeat_miss_limit": 3, "handshake_timeout_ms": 2000, "frame_timeout_ms": 2000,
//              "max_payload": 4194304, "max_errors_per_session": 8,
//              "max_image_width": 1920, "max_image_height": 1080, "io_threads": 1,
//              "detector_workers": 1},
//     "detector": "embedded" | "gdino" | "kserve",
//     "gdino": {...},                           perception::gdino_config_from_json (when detector is gdino)
//     "kserve": {...},                          perception::kserve_config_from_json (when detector is kserve)
//     "similarity": {"tau": 0.5, "normalization": "divide_by_two" | "max_over_matched_pairs"},
//     "task": {"instruction": "", "planner": "rules" | "llm", "fallback_rules": true},
//     "planner": {...}                          planner::planner_config_from_json
//   }
// Every key is optional; unknown keys are errors; errors name the key and the allowed range.

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "grasp/host_link/server.hpp"
#include "grasp/session/psk.hpp"

namespace grasp::host_link {

// The config's link.psk_hex / link.psk_file as written. Parsing never reads the file: a service
// hands its key over with a flag (systemd's LoadCredential + --psk-file), and the file the
// config names may be one the service's user cannot read.
struct PskSource {
  std::string hex;
  std::string file;
};

struct ServeConfig {
  std::string path;     // the file it was read from; empty: the defaults
  ServerConfig server;  // server.psk stays empty until resolve_link_psk
  PskSource psk_source;
  std::string log_level = "info";
  std::int64_t stats_interval_s = 30;
  std::string detector = "embedded";
  nlohmann::json gdino;    // null unless present; parsed by the perception library
  nlohmann::json kserve;   // null unless present; parsed by the perception library
  nlohmann::json planner;  // null unless present; planner::planner_config_from_json
  std::string task_instruction;
  std::string task_planner = "rules";
  bool task_fallback_rules = true;
};

Result<ServeConfig> parse_serve_config(const nlohmann::json& j);
Result<ServeConfig> load_serve_config(const std::string& path);

// The link key, first found of: the --psk-file flag, the GRASP_LINK_PSK variable (hex; pass
// std::getenv's result), the config's psk_hex / psk_file. Only the winner is read, so a flag
// overrides a config naming an unreadable file. Both empty everywhere -> an empty key.
Result<session::Psk> resolve_link_psk(const std::string& psk_file_flag, const char* env_hex, const PskSource& config);

// The effective config as JSON, in the file's own shape (check-config prints it). The key is
// never printed: "psk" shows its length and where it came from is the caller's to say.
nlohmann::json to_json(const ServeConfig& c);

// spdlog level names as accepted by --log-level and "log_level".
bool is_log_level(const std::string& name) noexcept;

}  // namespace grasp::host_link
