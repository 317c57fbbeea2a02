#pragma once
// Link keys per identity: which key authenticates a robot, and which an operator.
//
// Every robot has its own key, and operators have one more key of their own. The host holds a
// KeyRing that answers "the key of robot NAME" and "the operator key"; the robot holds only its
// own key (its link.psk_file) and an operator only the operator key. The key a Hello is checked
// against is picked from the Hello's role and robot_name, so:
//   - a robot's key cannot claim another robot's name: the HelloAck and the session keys come
//     from the named robot's key, and the Hello must carry a tag under that key;
//   - a robot's key cannot open an operator session: an operator Hello is checked against the
//     operator key;
//   - only a host holding robot NAME's key (or the master it was derived from) can answer NAME:
//     the robot checks the HelloAck's tag with its own key, and the session keys come from it
//     and both nonces (handshake.hpp).
//
// Where the keys come from (KeyRing's modes):
//   master     robot key = HKDF-SHA256(master, salt = "", info = "grasp-robot-key-v1" 0x00 NAME),
//              operator key = HKDF-SHA256(master, salt = "", info = "grasp-operator-key-v1"),
//              32 bytes each (RFC 5869, OpenSSL EVP_PKEY_HKDF). The labels keep the two kinds apart,
//              and the 0x00 + name keeps every robot's key its own.
//   directory  robot key = the hex in <dir>/<NAME>.key, read at each handshake (a key is rotated or
//              revoked by replacing or removing its file; no restart); the operator key is a
//              separate file.
//   shared     one pre-shared key for every robot and operator (the compatibility mode: any
//              holder can be any robot, an operator or the host).
//   unsigned   no keys at all (development only).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/result.hpp"
#include "grasp/session/psk.hpp"

namespace grasp::session {

inline constexpr std::string_view kRobotKeyLabel = "grasp-robot-key-v1";
inline constexpr std::string_view kOperatorKeyLabel = "grasp-operator-key-v1";
inline constexpr std::size_t kDerivedKeySize = 32;

// RFC 5869 HKDF with SHA-256 (extract then expand) through OpenSSL's EVP_PKEY_HKDF.
Result<std::vector<std::uint8_t>> hkdf_sha256(std::span<const std::uint8_t> ikm, std::span<const std::uint8_t> salt,
                                              std::span<const std::uint8_t> info, std::size_t length);

// The master-derived keys (see above). The master must be >= proto::kMinPskSize bytes; the
// robot name 1..64 bytes.
Result<Psk> derive_robot_key(std::span<const std::uint8_t> master, std::string_view robot);
Result<Psk> derive_operator_key(std::span<const std::uint8_t> master);

// A robot name that can name a key file: 1..64 of [A-Za-z0-9._-], not starting with '.'.
[[nodiscard]] bool is_key_file_name(std::string_view robot) noexcept;

enum class KeyScope : std::uint8_t { kRobot, kOperator };

class KeyRing {
 public:
  enum class Mode : std::uint8_t { kUnsigned, kShared, kMaster, kDirectory };

  KeyRing() = default;  // unsigned
  static KeyRing shared(Psk psk);
  static KeyRing from_master(Psk master);
  // Robot keys from the master, the operator key given (a separately held operator key).
  static KeyRing from_master(Psk master, Psk operator_key);
  // operator_key empty: no operator sessions.
  static KeyRing from_directory(std::string dir, Psk operator_key);

  // The key `scope` NAME must hold. Errors (kBadAuth) say which key is missing, never its bytes.
  [[nodiscard]] Result<Psk> key_for(KeyScope scope, std::string_view robot) const;
  [[nodiscard]] Mode mode() const noexcept { return mode_; }
  [[nodiscard]] bool is_unsigned() const noexcept { return mode_ == Mode::kUnsigned; }
  // For logs: "per-robot keys derived from a master key", ...
  [[nodiscard]] std::string describe() const;

 private:
  Mode mode_ = Mode::kUnsigned;
  Psk key_;           // shared: the PSK; master: the master; directory: the operator key
  Psk operator_key_;  // master with an operator key of its own
  std::string dir_;
};

// A fresh random key of kDerivedKeySize bytes (OpenSSL's CSPRNG): a master, an operator or a
// robot key for the key directory.
Result<Psk> new_key();

// The hex text of a key (64 digits + newline), as `grasp-host keys` writes it.
std::string key_hex(std::span<const std::uint8_t> key);

}  // namespace grasp::session
