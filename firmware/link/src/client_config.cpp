#include "grasp/link/client_config.hpp"

#include <unistd.h>

#include <array>

#include <nlohmann/json.hpp>

#include "grasp/session/json_reader.hpp"
#include "grasp/session/psk.hpp"

namespace grasp::link {

Result<std::string> robot_name_from_hostname(const std::string& hostname) {
  std::string name;
  for (const char ch : hostname) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '_' || ch == '-';
    if (name.empty() && (ch == '.' || ch == '-')) continue;
    name.push_back(ok ? ch : '-');
    if (name.size() == proto::kMaxNameLength) break;
  }
  if (name.empty()) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.robot_name: \"auto\" needs a hostname, got \"" + hostname + "\" (set link.robot_name)");
  }
  return name;
}

Result<ClientConfig> parse_client_config(const nlohmann::json& j) {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0) host[0] = '\0';
  return parse_client_config(j, std::string(host.data()));
}

Result<ClientConfig> parse_client_config(const nlohmann::json& j, const std::string& hostname) {
  ClientConfig c;
  c.robot_name = "auto";
  std::string psk_hex, psk_file;
  session::JsonSection s(
      j, "link",
      {"host", "port", "robot_name", "psk_hex", "psk_file", "allow_unsigned", "link_id", "heartbeat_period_ms",
       "heartbeat_miss_limit", "connect_timeout_ms", "handshake_timeout_ms", "max_payload", "backoff"});
  s.string("host", 253, c.host)
      .integer("port", 1, 65535, c.port)
      .string("robot_name", 64, c.robot_name)
      .string("psk_hex", 256, psk_hex)
      .string("psk_file", 4096, psk_file)
      .boolean("allow_unsigned", c.allow_unsigned)
      .integer("link_id", 0, 255, c.link_id)
      .integer("heartbeat_period_ms", 10, 60'000, c.heartbeat.period_ms)
      .integer("heartbeat_miss_limit", 1, 100, c.heartbeat.miss_limit)
      .integer("connect_timeout_ms", 1, 600'000, c.connect_timeout_ms)
      .integer("handshake_timeout_ms", 1, 600'000, c.handshake_timeout_ms)
      .integer("max_payload", 1024, 64 << 20, c.max_payload);
  s.section("backoff", {"initial_ms", "max_ms", "multiplier", "jitter"})
      .integer("initial_ms", 1, 600'000, c.backoff.initial_ms)
      .integer("max_ms", 1, 3'600'000, c.backoff.max_ms)
      .number("multiplier", 1.0, 10.0, c.backoff.multiplier)
      .number("jitter", 0.0, 1.0, c.backoff.jitter);
  if (auto st = s.status(); !st) return st.error();
  if (c.robot_name == "auto") {
    auto name = robot_name_from_hostname(hostname);
    if (!name) return name.error();
    c.robot_name = std::move(*name);
  }
  auto psk = session::resolve_psk("link", psk_hex, psk_file);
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
