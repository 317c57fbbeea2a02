#include "grasp/host_link/serve_config.hpp"

#include <fstream>

#include "grasp/session/json_fields.hpp"

namespace grasp::host_link {

using session::check_known_keys;
using session::read_bool;
using session::read_double;
using session::read_int;
using session::read_string;

bool is_log_level(const std::string& n) noexcept {
  return n == "trace" || n == "debug" || n == "info" || n == "warn" || n == "error" || n == "critical" || n == "off";
}

namespace {

Status parse_link(const nlohmann::json& j, ServerConfig& c) {
  constexpr std::string_view p = "link";
  if (auto s = check_known_keys(
          j, p,
          {"bind", "port", "name", "psk_hex", "psk_file", "allow_unsigned", "max_sessions", "heartbeat_period_ms",
           "heartbeat_miss_limit", "handshake_timeout_ms", "frame_timeout_ms", "max_payload", "max_errors_per_session",
           "max_image_width", "max_image_height", "io_threads"});
      !s) {
    return s;
  }
  std::int64_t port = c.port, max_sessions = static_cast<std::int64_t>(c.max_sessions), hb = c.heartbeat.period_ms,
               miss = c.heartbeat.miss_limit, max_payload = c.max_payload, max_err = c.max_errors_per_session,
               mw = c.jpeg_limits.max_width, mh = c.jpeg_limits.max_height,
               io_threads = static_cast<std::int64_t>(c.io_threads);
  std::string psk_hex, psk_file;
  Status s;
  if (!(s = read_string(j, p, "bind", 64, c.bind_address))) return s;
  if (!(s = read_int(j, p, "port", 0, 65535, port))) return s;
  if (!(s = read_string(j, p, "name", 64, c.name))) return s;
  if (!(s = read_string(j, p, "psk_hex", 256, psk_hex))) return s;
  if (!(s = read_string(j, p, "psk_file", 4096, psk_file))) return s;
  if (!(s = read_bool(j, p, "allow_unsigned", c.allow_unsigned))) return s;
  if (!(s = read_int(j, p, "max_sessions", 1, 1024, max_sessions))) return s;
  if (!(s = read_int(j, p, "heartbeat_period_ms", 10, 60'000, hb))) return s;
  if (!(s = read_int(j, p, "heartbeat_miss_limit", 1, 100, miss))) return s;
  if (!(s = read_int(j, p, "handshake_timeout_ms", 1, 600'000, c.handshake_timeout_ms))) return s;
  if (!(s = read_int(j, p, "frame_timeout_ms", 1, 600'000, c.frame_timeout_ms))) return s;
  if (!(s = read_int(j, p, "max_payload", 1024, 64 << 20, max_payload))) return s;
  if (!(s = read_int(j, p, "max_errors_per_session", 1, 1'000'000, max_err))) return s;
  if (!(s = read_int(j, p, "max_image_width", 16, 8192, mw))) return s;
  if (!(s = read_int(j, p, "max_image_height", 16, 8192, mh))) return s;
  if (!(s = read_int(j, p, "io_threads", 1, 64, io_threads))) return s;
  c.port = static_cast<std::uint16_t>(port);
  c.max_sessions = static_cast<std::size_t>(max_sessions);
  c.io_threads = static_cast<std::size_t>(io_threads);
  c.heartbeat = {hb, static_cast<int>(miss)};
  c.max_payload = static_cast<std::uint32_t>(max_payload);
  c.max_errors_per_session = static_cast<int>(max_err);
  c.jpeg_limits.max_width = static_cast<int>(mw);
  c.jpeg_limits.max_height = static_cast<int>(mh);
  c.jpeg_limits.max_pixels = mw * mh;
  c.jpeg_limits.max_bytes = c.max_payload;
  auto psk = session::resolve_psk(p, psk_hex, psk_file);
  if (!psk) return psk.error();
  c.psk = std::move(*psk);
  return {};
}

}  // namespace

Result<ServeConfig> parse_serve_config(const nlohmann::json& j) {
  ServeConfig c;
  constexpr std::string_view p = "config";
  if (auto s = check_known_keys(
          j, p, {"log_level", "stats_interval_s", "link", "detector", "gdino", "similarity", "task", "planner"});
      !s) {
    return s.error();
  }
  Status s;
  if (!(s = read_string(j, p, "log_level", 16, c.log_level))) return s.error();
  if (!is_log_level(c.log_level)) {
    return make_error(
        ErrorCode::kInvalidArgument,
        "log_level: must be one of trace, debug, info, warn, error, critical, off; got \"" + c.log_level + "\"");
  }
  if (!(s = read_int(j, p, "stats_interval_s", 0, 86'400, c.stats_interval_s))) return s.error();
  if (auto it = j.find("link"); it != j.end()) {
    if (!(s = parse_link(*it, c.server))) return s.error();
  }
  if (!(s = read_string(j, p, "detector", 16, c.detector))) return s.error();
  if (c.detector != "embedded" && c.detector != "gdino") {
    return make_error(ErrorCode::kInvalidArgument,
                      "detector: must be \"embedded\" or \"gdino\", got \"" + c.detector + "\"");
  }
  if (auto it = j.find("gdino"); it != j.end()) c.gdino = *it;
  if (auto it = j.find("similarity"); it != j.end()) {
    constexpr std::string_view ps = "similarity";
    if (!(s = check_known_keys(*it, ps, {"tau", "normalization"}))) return s.error();
    if (!(s = read_double(*it, ps, "tau", 0.0, 1.0, c.server.similarity.tau))) return s.error();
    std::string norm = "divide_by_two";
    if (!(s = read_string(*it, ps, "normalization", 32, norm))) return s.error();
    if (norm == "divide_by_two") {
      c.server.similarity.normalization = perception::Normalization::kDivideByTwo;
    } else if (norm == "max_over_matched_pairs") {
      c.server.similarity.normalization = perception::Normalization::kMaxOverMatchedPairs;
    } else {
      return make_error(
          ErrorCode::kInvalidArgument,
          "similarity.normalization: must be \"divide_by_two\" or \"max_over_matched_pairs\", got \"" + norm + "\"");
    }
  }
  if (auto it = j.find("task"); it != j.end()) {
    constexpr std::string_view pt = "task";
    if (!(s = check_known_keys(*it, pt, {"instruction", "planner", "fallback_rules"}))) return s.error();
    if (!(s = read_string(*it, pt, "instruction", kMaxInstructionChars, c.task_instruction))) return s.error();
    if (!(s = read_string(*it, pt, "planner", 8, c.task_planner))) return s.error();
    if (c.task_planner != "rules" && c.task_planner != "llm") {
      return make_error(ErrorCode::kInvalidArgument,
                        "task.planner: must be \"rules\" or \"llm\", got \"" + c.task_planner + "\"");
    }
    if (!(s = read_bool(*it, pt, "fallback_rules", c.task_fallback_rules))) return s.error();
  }
  return c;
}

Result<ServeConfig> load_serve_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, "config: cannot read \"" + path + "\"");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, "config: \"" + path + "\" is not valid JSON");
  auto c = parse_serve_config(j);
  if (!c) return make_error(c.error().code, path + ": " + c.error().message);
  return c;
}

}  // namespace grasp::host_link
