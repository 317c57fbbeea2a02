#pragma once
// Strict JSON config readers shared by the two daemons' link sections (start-up only; they
// allocate). Every error names the full key and the allowed range:
//   "link.port: must be an integer in [1, 65535], got 70000"
// and keys not in the allowed set are errors ("link.prot: unknown key"), so typos cannot pass.

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/proto/result.hpp"

namespace grasp::session {

Status check_known_keys(const nlohmann::json& obj, std::string_view prefix,
                        std::initializer_list<std::string_view> keys);
// Each reader leaves `out` unchanged when the key is absent.
Status read_int(const nlohmann::json& obj, std::string_view prefix, std::string_view key, std::int64_t min,
                std::int64_t max, std::int64_t& out);
Status read_double(const nlohmann::json& obj, std::string_view prefix, std::string_view key, double min, double max,
                   double& out);
Status read_bool(const nlohmann::json& obj, std::string_view prefix, std::string_view key, bool& out);
Status read_string(const nlohmann::json& obj, std::string_view prefix, std::string_view key, std::size_t max_len,
                   std::string& out);

// The pre-shared key from `psk_hex` (inline) or `psk_file` (a file holding the hex; whitespace
// ignored). Both empty -> empty key. Both set -> error. Errors name the key.
Result<std::vector<std::uint8_t>> resolve_psk(std::string_view prefix, const std::string& psk_hex,
                                              const std::string& psk_file);

}  // namespace grasp::session
