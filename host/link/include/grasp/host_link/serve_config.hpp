#pragma once
// grasp-host's JSON config (the file `grasp-host serve --config` reads; default /etc/grasp/host.json):
//   {
//     "log_level": "info",                      trace|debug|info|warn|error|critical|off
//     "stats_interval_s": 30,                   0: never log the counters
//     "link": {"bind": "0.0.0.0", "port": 7700, "name": "grasp-host",
//              one of: "master_key_file": ""   per-robot keys derived from a master key (HKDF-SHA256)
//                      "key_dir": ""           per-robot keys in DIR/<robot>.key
//                      "psk_hex" | "psk_file"  one shared key (compatibility mode)
//              "operator_key_file": "",        the operator key (key_dir: required for operators;
//                                              master: overrides the derived one)
//              "allow_unsigned": false, "max_sessions": 16, "max_pending": 32,
//              "max_pending_per_address": 4, "heartbeat_period_ms": 200,
//              "heartbeat_miss_limit": 3, "handshake_timeout_ms": 500, "frame_timeout_ms": 2000,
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

// The config's link key settings as written. Parsing never reads a file: a service hands its
// keys over with flags (systemd's LoadCredential + --psk-file / --master-key-file / --key-dir),
// and the files the config names may be ones the service's user cannot read.
struct PskSource {
  std::string hex;
  std::string file;
  std::string key_dir;
  std::string master_key_file;
  std::string operator_key_file;
};

// The key flags of serve / check-config / task; each overrides the config's setting of its kind.
struct KeyFlags {
  std::string psk_file;
  std::string key_dir;
  std::string master_key_file;
  std::string operator_key_file;
};

// What the server authenticates with: per-robot keys in `ring`, or the one shared `psk`.
struct LinkKeys {
  session::KeyRing ring;
  session::Psk psk;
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

// The server's keys. A key flag (--master-key-file, --key-dir, --psk-file) picks its mode and
// overrides the config's; else GRASP_LINK_PSK (a shared key, hex); else the config. At most one
// mode may be chosen. Only the winner's files are read.
Result<LinkKeys> resolve_link_keys(const KeyFlags& flags, const char* env_hex, const PskSource& config);

// The key an operator (`grasp-host task`) holds: --operator-key-file, else the operator key
// derived from --master-key-file, else --psk-file / GRASP_LINK_PSK, else the config's
// operator_key_file, master_key_file or shared key, in that order.
Result<session::Psk> resolve_operator_key(const KeyFlags& flags, const char* env_hex, const PskSource& config);

// The effective config as JSON, in the file's own shape (check-config prints it). The key is
// never printed: "psk" shows its length and where it came from is the caller's to say.
nlohmann::json to_json(const ServeConfig& c);

// spdlog level names as accepted by --log-level and "log_level".
bool is_log_level(const std::string& name) noexcept;

}  // namespace grasp::host_link
