// The safe character set for names a peer sends (robot names, capabilities, FSM states): they are
// logged, shown in the web view and used in file names, so only [A-Za-z0-9._-] is allowed.
#include <cstdio>
#include <string>

#include "grasp/proto/messages.hpp"

namespace grasp::proto {
namespace {

Status check_name(std::string_view what, std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength) {
    return make_error(ErrorCode::kInvalidArgument, std::string(what) + ": length must be in [1," +
                                                       std::to_string(kMaxNameLength) + "], got " +
                                                       std::to_string(name.size()));
  }
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (is_safe_name_char(name[i])) continue;
    // The byte is named, never echoed: it may be a newline or an escape.
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(name[i])));
    return make_error(ErrorCode::kInvalidArgument, std::string(what) + ": byte " + std::to_string(i) + " is " + hex +
                                                       ", allowed are A-Z a-z 0-9 . _ -");
  }
  return {};
}

}  // namespace

bool is_safe_name_char(char c) noexcept {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
}

Status valid_robot_name(std::string_view name) { return check_name("robot_name", name); }

Status valid_state_name(std::string_view state) { return check_name("fsm_state", state); }

Status valid_name(std::string_view path, std::string_view name) { return check_name(path, name); }

}  // namespace grasp::proto
