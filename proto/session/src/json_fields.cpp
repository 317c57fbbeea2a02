#include "grasp/session/json_fields.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "grasp/proto/frame.hpp"

namespace grasp::session {
namespace {
std::string name(std::string_view prefix, std::string_view key) { return std::string(prefix) + "." + std::string(key); }
Error bad(std::string_view prefix, std::string_view key, const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, name(prefix, key) + ": " + what);
}
}  // namespace

Status check_known_keys(const nlohmann::json& obj, std::string_view prefix,
                        std::initializer_list<std::string_view> keys) {
  if (!obj.is_object()) return make_error(ErrorCode::kInvalidArgument, std::string(prefix) + ": must be an object");
  for (const auto& [k, v] : obj.items()) {
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) return bad(prefix, k, "unknown key");
  }
  return {};
}

Status read_int(const nlohmann::json& obj, std::string_view prefix, std::string_view key, std::int64_t min,
                std::int64_t max, std::int64_t& out) {
  const auto it = obj.find(std::string(key));
  if (it == obj.end()) return {};
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!it->is_number_integer()) return bad(prefix, key, "must be an integer in " + range + ", got " + it->dump());
  const auto v = it->get<std::int64_t>();
  if (v < min || v > max) return bad(prefix, key, "must be an integer in " + range + ", got " + std::to_string(v));
  out = v;
  return {};
}

Status read_double(const nlohmann::json& obj, std::string_view prefix, std::string_view key, double min, double max,
                   double& out) {
  const auto it = obj.find(std::string(key));
  if (it == obj.end()) return {};
  std::ostringstream range;
  range << "[" << min << ", " << max << "]";
  if (!it->is_number()) return bad(prefix, key, "must be a number in " + range.str() + ", got " + it->dump());
  const auto v = it->get<double>();
  if (!(v >= min && v <= max)) return bad(prefix, key, "must be in " + range.str() + ", got " + it->dump());
  out = v;
  return {};
}

Status read_bool(const nlohmann::json& obj, std::string_view prefix, std::string_view key, bool& out) {
  const auto it = obj.find(std::string(key));
  if (it == obj.end()) return {};
  if (!it->is_boolean()) return bad(prefix, key, "must be true or false, got " + it->dump());
  out = it->get<bool>();
  return {};
}

Status read_string(const nlohmann::json& obj, std::string_view prefix, std::string_view key, std::size_t max_len,
                   std::string& out) {
  const auto it = obj.find(std::string(key));
  if (it == obj.end()) return {};
  if (!it->is_string()) return bad(prefix, key, "must be a string, got " + it->dump());
  auto v = it->get<std::string>();
  if (v.size() > max_len) return bad(prefix, key, "must be at most " + std::to_string(max_len) + " characters");
  out = std::move(v);
  return {};
}

Result<std::vector<std::uint8_t>> resolve_psk(std::string_view prefix, const std::string& psk_hex,
                                              const std::string& psk_file) {
  if (!psk_hex.empty() && !psk_file.empty()) {
    return bad(prefix, "psk_hex", "set either psk_hex or psk_file, not both");
  }
  std::string hex = psk_hex;
  std::string key = "psk_hex";
  if (!psk_file.empty()) {
    key = "psk_file";
    std::ifstream in(psk_file);
    if (!in) return make_error(ErrorCode::kNotFound, name(prefix, key) + ": cannot read \"" + psk_file + "\"");
    std::ostringstream ss;
    ss << in.rdbuf();
    hex = ss.str();
    hex.erase(std::remove_if(hex.begin(), hex.end(), [](unsigned char c) { return std::isspace(c) != 0; }), hex.end());
    if (hex.empty()) return bad(prefix, key, "\"" + psk_file + "\" is empty");
  }
  if (hex.empty()) return std::vector<std::uint8_t>{};
  auto psk = proto::parse_psk_hex(hex);
  if (!psk) return bad(prefix, key, psk.error().message);
  return psk;
}

}  // namespace grasp::session
