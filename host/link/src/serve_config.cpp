#include "grasp/host_link/serve_config.hpp"

#include <algorithm>
#include <array>
#include <fstream>

#include "grasp/session/json_reader.hpp"
#include "grasp/session/psk.hpp"

namespace grasp::host_link {

namespace {

constexpr std::array<std::string_view, 7> kLogLevels = {"trace", "debug", "info", "warn", "error", "critical", "off"};

Status parse_link(const session::JsonSection& root, ServerConfig& c, PskSource& psk) {
  session::JsonSection s = root.section("link", {"bind",
                                                 "port",
                                                 "name",
                                                 "psk_hex",
                                                 "psk_file",
                                                 "key_dir",
                                                 "master_key_file",
                                                 "operator_key_file",
                                                 "allow_unsigned",
                                                 "max_sessions",
                                                 "max_pending",
                                                 "max_pending_per_address",
                                                 "heartbeat_period_ms",
                                                 "heartbeat_miss_limit",
                                                 "handshake_timeout_ms",
                                                 "frame_timeout_ms",
                                                 "max_payload",
                                                 "max_errors_per_session",
                                                 "max_image_width",
                                                 "max_image_height",
                                                 "io_threads",
                                                 "detector_workers"});
  s.string("bind", 64, c.bind_address)
      .integer("port", 0, 65535, c.port)
      .string("name", 64, c.name)
      .string("psk_hex", 256, psk.hex)
      .string("psk_file", 4096, psk.file)
      .string("key_dir", 4096, psk.key_dir)
      .string("master_key_file", 4096, psk.master_key_file)
      .string("operator_key_file", 4096, psk.operator_key_file)
      .boolean("allow_unsigned", c.allow_unsigned)
      .integer("max_sessions", 1, 1024, c.max_sessions)
      .integer("max_pending", 1, 4096, c.max_pending)
      .integer("max_pending_per_address", 1, 4096, c.max_pending_per_address)
      .integer("heartbeat_period_ms", 10, 60'000, c.heartbeat.period_ms)
      .integer("heartbeat_miss_limit", 1, 100, c.heartbeat.miss_limit)
      .integer("handshake_timeout_ms", 1, 600'000, c.handshake_timeout_ms)
      .integer("frame_timeout_ms", 1, 600'000, c.frame_timeout_ms)
      .integer("max_payload", 1024, 64 << 20, c.max_payload)
      .integer("max_errors_per_session", 1, 1'000'000, c.max_errors_per_session)
      .integer("max_image_width", 16, 8192, c.jpeg_limits.max_width)
      .integer("max_image_height", 16, 8192, c.jpeg_limits.max_height)
      .integer("io_threads", 1, 64, c.io_threads)
      .integer("detector_workers", 1, 64, c.detector_workers);
  if (!s.ok() || !root.has("link")) return s.status();
  c.jpeg_limits.max_pixels = static_cast<std::int64_t>(c.jpeg_limits.max_width) * c.jpeg_limits.max_height;
  c.jpeg_limits.max_bytes = c.max_payload;
  if (!psk.hex.empty() && !psk.file.empty()) {
    return make_error(ErrorCode::kInvalidArgument, "link.psk_hex: set either psk_hex or psk_file, not both");
  }
  const int modes = static_cast<int>(!psk.hex.empty() || !psk.file.empty()) + static_cast<int>(!psk.key_dir.empty()) +
                    static_cast<int>(!psk.master_key_file.empty());
  if (modes > 1) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.master_key_file: set one of master_key_file, key_dir or psk_hex/psk_file");
  }
  if (!psk.operator_key_file.empty() && psk.key_dir.empty() && psk.master_key_file.empty()) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.operator_key_file: only with per-robot keys (key_dir or master_key_file)");
  }
  return {};
}

// The operator key of a per-robot mode: the file when given, else derived from the master.
Result<session::Psk> operator_key(const std::string& file, std::string_view file_source, const session::Psk& master) {
  if (!file.empty()) return session::psk_from_file(file_source, file);
  if (master.empty()) return session::Psk{};
  return session::derive_operator_key(master);
}

}  // namespace

bool is_log_level(const std::string& n) noexcept {
  return std::find(kLogLevels.begin(), kLogLevels.end(), n) != kLogLevels.end();
}

Result<ServeConfig> parse_serve_config(const nlohmann::json& j) {
  ServeConfig c;
  session::JsonSection s(
      j, "", {"log_level", "stats_interval_s", "link", "detector", "gdino", "kserve", "similarity", "task", "planner"});
  s.choice("log_level", c.log_level, kLogLevels).integer("stats_interval_s", 0, 86'400, c.stats_interval_s);
  if (auto st = parse_link(s, c.server, c.psk_source); !st) return st.error();
  s.choice("detector", c.detector, {"embedded", "gdino", "kserve"});
  if (const auto* g = s.get("gdino")) c.gdino = *g;
  if (const auto* k = s.get("kserve")) c.kserve = *k;
  if (const auto* p = s.get("planner")) c.planner = *p;
  s.section("similarity", {"tau", "normalization"})
      .number("tau", 0.0, 1.0, c.server.similarity.tau)
      .choice<perception::Normalization>("normalization", c.server.similarity.normalization,
                                         {{"divide_by_two", perception::Normalization::kDivideByTwo},
                                          {"max_over_matched_pairs", perception::Normalization::kMaxOverMatchedPairs}});
  s.section("task", {"instruction", "planner", "fallback_rules"})
      .string("instruction", kMaxInstructionChars, c.task_instruction)
      .choice("planner", c.task_planner, {"rules", "llm"})
      .boolean("fallback_rules", c.task_fallback_rules);
  if (auto st = s.status(); !st) return st.error();
  return c;
}

Result<ServeConfig> load_serve_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, "config: cannot read \"" + path + "\"");
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, "config: \"" + path + "\" is not valid JSON");
  auto c = parse_serve_config(j);
  if (!c) return make_error(c.error().code, path + ": " + c.error().message);
  c->path = path;
  return c;
}

nlohmann::json to_json(const ServeConfig& c) {
  const ServerConfig& s = c.server;
  nlohmann::json link = {
      {"bind", s.bind_address},
      {"port", s.port},
      {"name", s.name},
      {"psk", std::to_string(s.psk.size()) + " bytes"},
      {"keys", s.keys.is_unsigned() ? session::KeyRing::shared(s.psk).describe() : s.keys.describe()},
      // The key files as configured (paths, never their contents), so check-config shows them.
      {"master_key_file", c.psk_source.master_key_file},
      {"key_dir", c.psk_source.key_dir},
      {"operator_key_file", c.psk_source.operator_key_file},
      {"allow_unsigned", s.allow_unsigned},
      {"max_sessions", s.max_sessions},
      {"max_pending", s.max_pending},
      {"max_pending_per_address", s.max_pending_per_address},
      {"heartbeat_period_ms", s.heartbeat.period_ms},
      {"heartbeat_miss_limit", s.heartbeat.miss_limit},
      {"handshake_timeout_ms", s.handshake_timeout_ms},
      {"frame_timeout_ms", s.frame_timeout_ms},
      {"max_payload", s.max_payload},
      {"max_errors_per_session", s.max_errors_per_session},
      {"max_image_width", s.jpeg_limits.max_width},
      {"max_image_height", s.jpeg_limits.max_height},
      {"io_threads", s.io_threads},
      {"detector_workers", s.detector_workers}};
  nlohmann::json j = {
      {"log_level", c.log_level},
      {"stats_interval_s", c.stats_interval_s},
      {"link", link},
      {"detector", c.detector},
      {"similarity",
       {{"tau", s.similarity.tau},
        {"normalization", s.similarity.normalization == perception::Normalization::kDivideByTwo
                              ? "divide_by_two"
                              : "max_over_matched_pairs"}}},
      {"task",
       {{"instruction", c.task_instruction}, {"planner", c.task_planner}, {"fallback_rules", c.task_fallback_rules}}}};
  if (!c.gdino.is_null()) j["gdino"] = c.gdino;
  if (!c.kserve.is_null()) {
    j["kserve"] = c.kserve;
    if (j["kserve"].contains("token")) j["kserve"]["token"] = "(set)";  // printed configs never show secrets
  }
  if (!c.planner.is_null()) j["planner"] = c.planner;
  return j;
}

Result<session::Psk> resolve_link_psk(const std::string& psk_file_flag, const char* env_hex, const PskSource& config) {
  if (!psk_file_flag.empty()) return session::psk_from_file("--psk-file", psk_file_flag);
  if (env_hex != nullptr && *env_hex != '\0') return session::psk_from_hex("GRASP_LINK_PSK", env_hex);
  return session::resolve_psk("link", config.hex, config.file);
}

Result<LinkKeys> resolve_link_keys(const KeyFlags& f, const char* env_hex, const PskSource& config) {
  const int flag_modes = static_cast<int>(!f.psk_file.empty()) + static_cast<int>(!f.key_dir.empty()) +
                         static_cast<int>(!f.master_key_file.empty());
  if (flag_modes > 1) {
    return make_error(ErrorCode::kInvalidArgument,
                      "--master-key-file: give one of --master-key-file, --key-dir, --psk-file");
  }
  LinkKeys out;
  PskSource src = config;
  if (flag_modes == 1 || (env_hex != nullptr && *env_hex != '\0')) src = PskSource{};
  if (!f.operator_key_file.empty()) src.operator_key_file = f.operator_key_file;
  const bool op_flag = !f.operator_key_file.empty();
  const std::string_view op_source = op_flag ? "--operator-key-file" : "link.operator_key_file";
  if (!f.master_key_file.empty() || !src.master_key_file.empty()) {
    const bool flag = !f.master_key_file.empty();
    auto master = session::psk_from_file(flag ? "--master-key-file" : "link.master_key_file",
                                         flag ? f.master_key_file : src.master_key_file);
    if (!master) return master.error();
    auto op = operator_key(src.operator_key_file, op_source, *master);
    if (!op) return op.error();
    // An explicit operator key replaces the derived one: a ring over the master with that override.
    out.ring = src.operator_key_file.empty() ? session::KeyRing::from_master(std::move(*master))
                                             : session::KeyRing::from_master(std::move(*master), std::move(*op));
    return out;
  }
  if (!f.key_dir.empty() || !src.key_dir.empty()) {
    auto op = operator_key(src.operator_key_file, op_source, {});
    if (!op) return op.error();
    out.ring = session::KeyRing::from_directory(!f.key_dir.empty() ? f.key_dir : src.key_dir, std::move(*op));
    return out;
  }
  if (op_flag) return make_error(ErrorCode::kInvalidArgument, "--operator-key-file: only with per-robot keys");
  auto psk = resolve_link_psk(f.psk_file, env_hex, config);
  if (!psk) return psk.error();
  out.psk = std::move(*psk);
  return out;
}

Result<session::Psk> resolve_operator_key(const KeyFlags& f, const char* env_hex, const PskSource& config) {
  if (!f.operator_key_file.empty()) return session::psk_from_file("--operator-key-file", f.operator_key_file);
  if (!f.master_key_file.empty()) {
    auto master = session::psk_from_file("--master-key-file", f.master_key_file);
    if (!master) return master.error();
    return session::derive_operator_key(*master);
  }
  if (!f.psk_file.empty() || (env_hex != nullptr && *env_hex != '\0')) return resolve_link_psk(f.psk_file, env_hex, {});
  if (!config.operator_key_file.empty())
    return session::psk_from_file("link.operator_key_file", config.operator_key_file);
  if (!config.master_key_file.empty()) {
    auto master = session::psk_from_file("link.master_key_file", config.master_key_file);
    if (!master) return master.error();
    return session::derive_operator_key(*master);
  }
  if (!config.key_dir.empty()) {
    return make_error(
        ErrorCode::kInvalidArgument,
        "link.key_dir: an operator needs the operator key (--operator-key-file or link.operator_key_file)");
  }
  return resolve_link_psk("", nullptr, config);
}

}  // namespace grasp::host_link
