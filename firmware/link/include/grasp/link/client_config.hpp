#pragma once
// The "link" section of grasp-fw's JSON config -> ClientConfig (start-up only).
//   {"host": "192.168.1.10", "port": 7700, "robot_name": "grasp-pi", "psk_hex": "..." | "psk_file": "/etc/grasp/psk",
//    "allow_unsigned": false, "link_id": 1, "heartbeat_period_ms": 200, "heartbeat_miss_limit": 3,
//    "connect_timeout_ms": 2000, "handshake_timeout_ms": 2000, "max_payload": 4194304,
//    "backoff": {"initial_ms": 100, "max_ms": 5000, "multiplier": 2.0, "jitter": 0.5}}
// Every key optional (defaults as in ClientConfig); unknown keys are errors; ranges checked.

#include <nlohmann/json_fwd.hpp>

#include "grasp/link/client.hpp"

namespace grasp::link {

Result<ClientConfig> parse_client_config(const nlohmann::json& link_section);
nlohmann::json to_json(const ClientConfig& cfg);  // without the key material

}  // namespace grasp::link
