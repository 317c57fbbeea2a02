#include "grasp/session/psk.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "grasp/proto/frame.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::session {

Result<Psk> psk_from_hex(std::string_view source, const std::string& hex) {
  auto psk = proto::parse_psk_hex(hex);
  if (!psk) return make_error(ErrorCode::kInvalidArgument, std::string(source) + ": " + psk.error().message);
  return psk;
}

Result<Psk> psk_from_file(std::string_view source, const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, std::string(source) + ": cannot read \"" + path + "\"");
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string hex = ss.str();
  hex.erase(std::remove_if(hex.begin(), hex.end(), [](unsigned char c) { return std::isspace(c) != 0; }), hex.end());
  if (hex.empty()) return make_error(ErrorCode::kInvalidArgument, std::string(source) + ": \"" + path + "\" is empty");
  return psk_from_hex(source, hex);
}

Result<Psk> resolve_psk(std::string_view prefix, const std::string& psk_hex, const std::string& psk_file) {
  if (!psk_hex.empty() && !psk_file.empty()) {
    return make_error(ErrorCode::kInvalidArgument,
                      join_key(prefix, "psk_hex") + ": set either psk_hex or psk_file, not both");
  }
  if (!psk_file.empty()) return psk_from_file(join_key(prefix, "psk_file"), psk_file);
  if (psk_hex.empty()) return Psk{};
  return psk_from_hex(join_key(prefix, "psk_hex"), psk_hex);
}

}  // namespace grasp::session
