#include "grasp/link/client_config.hpp"

#include <nlohmann/json.hpp>

#include "grasp/session/json_fields.hpp"

namespace grasp::link {

using session::check_known_keys;
using session::read_bool;
using session::read_double;
using session::read_int;
using session::read_string;
using session::resolve_psk;

Result<ClientConfig> parse_client_config(const nlohmann::json& j) {
  ClientConfig c;
  constexpr std::string_view p = "link";
  if (auto s = check_known_keys(
          j, p,
          {"host", "port", "robot_name", "psk_hex", "psk_file", "allow_unsigned", "link_id", "heartbeat_period_ms",
           "heartbeat_miss_limit", "connect_timeout_ms", "handshake_timeout_ms", "max_payload", "backoff"});
      !s) {
    return s.error();
  }
  std::int64_t port = c.port, link_id = c.link_id, hb = c.heartbeat.period_ms, miss = c.heartbeat.miss_limit,
               max_payload = c.max_payload;
  std::string psk_hex, psk_file;
  Status s;
  if (!(s = read_string(j, p, "host", 253, c.host))) return s.error();
  if (!(s = read_int(j, p, "port", 1, 65535, port))) return s.error();
  if (!(s = read_string(j, p, "robot_name", 64, c.robot_name))) return s.error();
  if (!(s = read_string(j, p, "psk_hex", 256, psk_hex))) return s.error();
  if (!(s = read_string(j, p, "psk_file", 4096, psk_file))) return s.error();
  if (!(s = read_bool(j, p, "allow_unsigned", c.allow_unsigned))) return s.error();
  if (!(s = read_int(j, p, "link_id", 0, 255, link_id))) return s.error();
  if (!(s = read_int(j, p, "heartbeat_period_ms", 10, 60'000, hb))) return s.error();
  if (!(s = read_int(j, p, "heartbeat_miss_limit", 1, 100, miss))) return s.error();
  if (!(s = read_int(j, p, "connect_timeout_ms", 1, 600'000, c.connect_timeout_ms))) return s.error();
  if (!(s = read_int(j, p, "handshake_timeout_ms", 1, 600'000, c.handshake_timeout_ms))) return s.error();
  if (!(s = read_int(j, p, "max_payload", 1024, 64 << 20, max_payload))) return s.error();
  if (auto it = j.find("backoff"); it != j.end()) {
    constexpr std::string_view pb = "link.backoff";
    if (!(s = check_known_keys(*it, pb, {"initial_ms", "max_ms", "multiplier", "jitter"}))) return s.error();
    if (!(s = read_int(*it, pb, "initial_ms", 1, 600'000, c.backoff.initial_ms))) return s.error();
    if (!(s = read_int(*it, pb, "max_ms", 1, 3'600'000, c.backoff.max_ms))) return s.error();
    if (!(s = read_double(*it, pb, "multiplier", 1.0, 10.0, c.backoff.multiplier))) return s.error();
    if (!(s = read_double(*it, pb, "jitter", 0.0, 1.0, c.backoff.jitter))) return s.error();
  }
  c.port = static_cast<std::uint16_t>(port);
  c.link_id = static_cast<std::uint8_t>(link_id);
  c.heartbeat.period_ms = hb;
  c.heartbeat.miss_limit = static_cast<int>(miss);
  c.max_payload = static_cast<std::uint32_t>(max_payload);
  auto psk = resolve_psk(p, psk_hex, psk_file);
  if (!psk) return psk.error();
  c.psk = std::move(*psk);
  if (auto v = validate(c); !v) return v.error();
  return c;
}

nlohmann::json to_json(const ClientConfig& c) {
  return {{"host", c.host},
          {"port", c.port},
          {"robot_name", c.robot_name},
          {"allow_unsigned", c.allow_unsigned},
          {"link_id", c.link_id},
          {"heartbeat_period_ms", c.heartbeat.period_ms},
          {"heartbeat_miss_limit", c.heartbeat.miss_limit},
          {"connect_timeout_ms", c.connect_timeout_ms},
          {"handshake_timeout_ms", c.handshake_timeout_ms},
          {"max_payload", c.max_payload},
          {"backoff",
           {{"initial_ms", c.backoff.initial_ms},
            {"max_ms", c.backoff.max_ms},
            {"multiplier", c.backoff.multiplier},
            {"jitter", c.backoff.jitter}}}};
}

}  // namespace grasp::link
