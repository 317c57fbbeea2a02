#pragma once
// Loading the link's pre-shared key (start-up only): from a config's psk_hex / psk_file pair,
// from a flag naming a file, or from an environment variable holding the hex.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/result.hpp"

namespace grasp::session {

using Psk = std::vector<std::uint8_t>;

// The key from `psk_hex` (inline) or `psk_file` (a file holding the hex; whitespace ignored),
// the two keys of config section `prefix`. Both empty -> empty key. Both set -> error. Errors
// name the key: "link.psk_file: cannot read \"/etc/grasp/psk\"".
Result<Psk> resolve_psk(std::string_view prefix, const std::string& psk_hex, const std::string& psk_file);

// The key as hex text / from a file holding the hex; errors start with `source` (a flag or a
// variable name: "--psk-file: cannot read \"x\"", "GRASP_LINK_PSK: ...").
Result<Psk> psk_from_hex(std::string_view source, const std::string& hex);
Result<Psk> psk_from_file(std::string_view source, const std::string& path);

}  // namespace grasp::session
