#pragma once
// The "link" section of grasp-fw's JSON config -> ClientConfig (start-up only).
//   {"host": "192.168.1.10", "port": 7700, "robot_name": "auto", "psk_hex": "..." | "psk_file": "/etc/grasp/psk",
//    "allow_unsigned": false, "link_id": 1, "heartbeat_period_ms": 200, "heartbeat_miss_limit": 3,
//    "connect_timeout_ms": 2000, "handshake_timeout_ms": 2000, "max_payload": 4194304,
//    "backoff": {"initial_ms": 100, "max_ms": 5000, "multiplier": 2.0, "jitter": 0.5}}
// Every key optional (defaults as in ClientConfig); unknown keys are errors; ranges checked.
// robot_name absent or "auto": this machine's hostname (robot_name_from_hostname), so two Pis on
// the shipped config do not share a name. psk_hex / psk_file: this robot's own key (per-robot
// keys on the host: `grasp-host keys derive`), or the one shared key in the compatibility mode.

#include <nlohmann/json_fwd.hpp>

#include <string>

#include "grasp/link/client.hpp"

namespace grasp::link {

Result<ClientConfig> parse_client_config(const nlohmann::json& link_section);
// As above with the hostname given (tests); parse_client_config passes gethostname()'s.
Result<ClientConfig> parse_client_config(const nlohmann::json& link_section, const std::string& hostname);

// A robot name made from a hostname: the characters outside A-Z a-z 0-9 . _ - become '-',
// leading '.' and '-' are dropped, at most 64 characters. Nothing left: an error naming
// link.robot_name.
Result<std::string> robot_name_from_hostname(const std::string& hostname);
nlohmann::json to_json(const ClientConfig& cfg);  // without the key material

}  // namespace grasp::link
