#include "grasp/session/keys.hpp"

#include <memory>

#include <openssl/evp.h>
#include <openssl/kdf.h>
#include <openssl/rand.h>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"

namespace grasp::session {

namespace {

Error bad_auth(std::string m) { return Error{ErrorCode::kBadAuth, std::move(m)}; }

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

Status check_master(std::span<const std::uint8_t> master) {
  if (master.size() < proto::kMinPskSize) {
    return make_error(ErrorCode::kInvalidArgument, "master key: must be >= " + std::to_string(proto::kMinPskSize) +
                                                       " bytes, got " + std::to_string(master.size()));
  }
  return {};
}

}  // namespace

Result<std::vector<std::uint8_t>> hkdf_sha256(std::span<const std::uint8_t> ikm, std::span<const std::uint8_t> salt,
                                              std::span<const std::uint8_t> info, std::size_t length) {
  std::unique_ptr<EVP_PKEY_CTX, decltype(&EVP_PKEY_CTX_free)> ctx(EVP_PKEY_CTX_new_id(EVP_PKEY_HKDF, nullptr),
                                                                  &EVP_PKEY_CTX_free);
  std::vector<std::uint8_t> out(length);
  std::size_t out_len = length;
  // OpenSSL wants non-null pointers even for empty inputs.
  static const std::uint8_t kEmpty = 0;
  const auto ptr = [](std::span<const std::uint8_t> s) { return s.empty() ? &kEmpty : s.data(); };
  if (!ctx || length == 0 || EVP_PKEY_derive_init(ctx.get()) <= 0 ||
      EVP_PKEY_CTX_set_hkdf_md(ctx.get(), EVP_sha256()) <= 0 ||
      EVP_PKEY_CTX_set1_hkdf_salt(ctx.get(), ptr(salt), static_cast<int>(salt.size())) <= 0 ||
      EVP_PKEY_CTX_set1_hkdf_key(ctx.get(), ptr(ikm), static_cast<int>(ikm.size())) <= 0 ||
      EVP_PKEY_CTX_add1_hkdf_info(ctx.get(), ptr(info), static_cast<int>(info.size())) <= 0 ||
      EVP_PKEY_derive(ctx.get(), out.data(), &out_len) <= 0 || out_len != length) {
    return make_error(ErrorCode::kInternal, "HKDF-SHA256 failed");
  }
  return out;
}

Result<Psk> derive_robot_key(std::span<const std::uint8_t> master, std::string_view robot) {
  if (auto s = check_master(master); !s) return s.error();
  if (robot.empty() || robot.size() > proto::kMaxNameLength) {
    return make_error(ErrorCode::kInvalidArgument, "robot name: must be 1..64 characters");
  }
  std::string info(kRobotKeyLabel);
  info.push_back('\0');
  info.append(robot);
  return hkdf_sha256(master, {}, bytes_of(info), kDerivedKeySize);
}

Result<Psk> derive_operator_key(std::span<const std::uint8_t> master) {
  if (auto s = check_master(master); !s) return s.error();
  return hkdf_sha256(master, {}, bytes_of(kOperatorKeyLabel), kDerivedKeySize);
}

bool is_key_file_name(std::string_view robot) noexcept {
  if (robot.empty() || robot.size() > proto::kMaxNameLength || robot.front() == '.') return false;
  for (const char ch : robot) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '_' || ch == '-';
    if (!ok) return false;
  }
  return true;
}

KeyRing KeyRing::shared(Psk psk) {
  KeyRing r;
  r.mode_ = psk.empty() ? Mode::kUnsigned : Mode::kShared;
  r.key_ = std::move(psk);
  return r;
}

KeyRing KeyRing::from_master(Psk master) {
  KeyRing r;
  r.mode_ = Mode::kMaster;
  r.key_ = std::move(master);
  return r;
}

KeyRing KeyRing::from_master(Psk master, Psk operator_key) {
  KeyRing r = from_master(std::move(master));
  r.operator_key_ = std::move(operator_key);
  return r;
}

KeyRing KeyRing::from_directory(std::string dir, Psk operator_key) {
  KeyRing r;
  r.mode_ = Mode::kDirectory;
  r.dir_ = std::move(dir);
  r.key_ = std::move(operator_key);
  return r;
}

Result<Psk> KeyRing::key_for(KeyScope scope, std::string_view robot) const {
  switch (mode_) {
    case Mode::kUnsigned:
      return Psk{};
    case Mode::kShared:
      return key_;
    case Mode::kMaster:
      if (scope == KeyScope::kRobot) return derive_robot_key(key_, robot);
      if (!operator_key_.empty()) return operator_key_;
      return derive_operator_key(key_);
    case Mode::kDirectory:
      break;
  }
  if (scope == KeyScope::kOperator) {
    if (key_.empty()) return bad_auth("no operator key is configured (link.operator_key_file)");
    return key_;
  }
  if (!is_key_file_name(robot)) return bad_auth("robot name '" + std::string(robot) + "' cannot name a key file");
  auto key = psk_from_file("key of robot '" + std::string(robot) + "'", dir_ + "/" + std::string(robot) + ".key");
  if (!key) return bad_auth(key.error().message);
  return key;
}

std::string KeyRing::describe() const {
  switch (mode_) {
    case Mode::kUnsigned:
      return "UNSIGNED: development only";
    case Mode::kShared:
      return "one shared pre-shared key (compatibility mode)";
    case Mode::kMaster:
      return "per-robot keys derived from a master key";
    case Mode::kDirectory:
      return "per-robot keys from " + dir_;
  }
  return "?";
}

Result<Psk> new_key() {
  Psk key(kDerivedKeySize);
  if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1) {
    return make_error(ErrorCode::kInternal, "the random generator failed");
  }
  return key;
}

std::string key_hex(std::span<const std::uint8_t> key) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(key.size() * 2 + 1);
  for (const std::uint8_t b : key) {
    out.push_back(kDigits[b >> 4]);
    out.push_back(kDigits[b & 0xF]);
  }
  out.push_back('\n');
  return out;
}

}  // namespace grasp::session
