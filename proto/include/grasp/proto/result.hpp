#pragma once
// Errors as values. Hot paths (decoder, control tick, detector) return Result<T>
// instead of throwing; exceptions are allowed only at start-up and in tools.
//
// std::expected is C++23 and clang-14 (our libFuzzer compiler) cannot use
// libstdc++'s <expected>, so this is the minimal subset we need.

#include <cassert>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace grasp {

enum class ErrorCode : int {
  kOk = 0,
  kInvalidArgument,  // a value out of range or of the wrong type (names the field)
  kTruncated,        // input ended early
  kTooLarge,         // a declared size exceeds the configured maximum
  kBadMagic,
  kBadVersion,
  kUnknownType,
  kBadCrc,
  kBadAuth,  // missing or wrong HMAC tag
  kReplay,   // sequence/timestamp outside the replay window
  kBadJson,
  kNotFound,  // a file or device that is absent
  kIo,
  kTimeout,
  kUnsupported,
  kNameInUse,  // a robot name that a live session already holds
  kInternal,
};

std::string_view to_string(ErrorCode code) noexcept;

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;

  [[nodiscard]] std::string describe() const;  // "<code>: <message>"
};

inline Error make_error(ErrorCode code, std::string message) { return Error{code, std::move(message)}; }

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const Error& error() const {
    assert(!ok());
    return std::get<1>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

// Result<void> equivalent.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT(google-explicit-constructor)
  static Status ok_status() { return {}; }
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  const Error& error() const {
    assert(!ok_);
    return error_;
  }

 private:
  Error error_{ErrorCode::kOk, {}};
  bool ok_ = true;
};

}  // namespace grasp
