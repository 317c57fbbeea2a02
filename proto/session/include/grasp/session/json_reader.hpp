#pragma once
// The one strict JSON config reader both daemons use (start-up only; it allocates).
//
// A JsonSection walks one JSON object: it rejects keys outside the allowed set, reads typed,
// range-checked values into the caller's fields and keeps the FIRST error; once an error is
// recorded every later read is a no-op, so call sites stay a linear list of reads and check
// status() once. Child sections (section(), and the sections of array elements) share their
// parent's error. Absent keys leave the output unchanged (the field keeps its default) unless
// required(key) was called first.
//
// Every message starts with the full dotted key path ("link.port", "arm.actuators[1].mix.claw";
// a top-level section with an empty path names keys bare). The wording, in full:
//   K: unknown key (allowed: a, b, c)
//   K: required
//   K: must be an object, got V
//   K: must be a number, got V
//   K: must be an integer, got V
//   K: must be in [a, b], got V               (numbers and integers alike)
//   K: must be true or false, got V
//   K: must be a string, got V
//   K: must not be empty
//   K: must be at most N characters, got M
//   K: must be one of a, b, c, got V
//   K: must be an array of N THINGS, got V     ("N to M", "at most M" for ranges of counts)
//   K[i]: ...                                  (the element's own error, same forms)
// plus the caller's own cross-field rules through fail(key, "must be ..., got x").
//
// Numbers: every number the reader writes (bounds, the offending number in a range error,
// computed values) goes through format_number(): shortest round-trip, fixed notation for
// magnitudes in [1e-4, 1e15) and scientific otherwise (0.99, 20000000, 1e-09; 2.0 is "2"),
// never "1.000000" or "1e+00". A value of the wrong type is shown as written (nlohmann's dump,
// cut after 40 characters: "high" with its quotes, 2.5, 1.0 for an integer key, [1,2]).

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/proto/result.hpp"

namespace grasp::session {

// The shortest decimal text that reads back as exactly `v` (see above).
std::string format_number(double v);
// A JSON value as an error message shows it: its dump, cut to 40 characters.
std::string show_json(const nlohmann::json& v);
// "a.b" ("b" when `prefix` is empty).
std::string join_key(std::string_view prefix, std::string_view key);

enum class Empty : std::uint8_t { kAllowed, kRejected };

// A list of allowed names (keys or choices), from a braced list or a std::array kept by the
// caller; it is only read during the call it is passed to.
class Names {
 public:
  Names(std::initializer_list<std::string_view> names) noexcept : names_(names.begin(), names.size()) {}
  template <std::size_t N>
  Names(const std::array<std::string_view, N>& names) noexcept
      : names_(names) {}  // NOLINT(google-explicit-constructor)
  [[nodiscard]] auto begin() const noexcept { return names_.begin(); }
  [[nodiscard]] auto end() const noexcept { return names_.end(); }
  [[nodiscard]] bool contains(std::string_view name) const noexcept;
  [[nodiscard]] std::string joined() const;  // "a, b, c"

 private:
  std::span<const std::string_view> names_;
};

class JsonSection {
 public:
  // `j` must outlive the section. `path` is the section's dotted key path ("" at the top).
  JsonSection(const nlohmann::json& j, std::string path, Names keys);
  // The section keeps a pointer to `j`: a temporary would dangle.
  JsonSection(const nlohmann::json&& j, std::string path, Names keys) = delete;

  // The object at `key` (absent: a section whose reads are all no-ops, or "K: required" after
  // required(key)). Shares this section's error.
  [[nodiscard]] JsonSection section(std::string_view key, Names keys) const;
  // The object `v` (an array element, say) at full path `path`; shares this section's error.
  [[nodiscard]] JsonSection section_at(const nlohmann::json& v, std::string path, Names keys) const;

  // Marks `key` as required: if it is absent, "K: required" (and the next read is a no-op).
  JsonSection& required(std::string_view key);

  JsonSection& number(std::string_view key, double min, double max, double& out);
  template <typename Int>
  JsonSection& integer(std::string_view key, std::type_identity_t<Int> min, std::type_identity_t<Int> max, Int& out);
  JsonSection& boolean(std::string_view key, bool& out);
  JsonSection& string(std::string_view key, std::size_t max_len, std::string& out, Empty empty = Empty::kAllowed);
  // A string that must be one of `names`.
  JsonSection& choice(std::string_view key, std::string& out, Names names);
  // A string naming one of `options`' values.
  template <typename E>
  JsonSection& choice(std::string_view key, E& out, std::initializer_list<std::pair<std::string_view, E>> options);
  // An array of min_count..max_count numbers, each in [min, max]; replaces `out` when present.
  JsonSection& numbers(std::string_view key, std::size_t min_count, std::size_t max_count, double min, double max,
                       std::vector<double>& out);
  template <typename Int>
  JsonSection& integers(std::string_view key, std::size_t min_count, std::size_t max_count,
                        std::type_identity_t<Int> min, std::type_identity_t<Int> max, std::vector<Int>& out);

  // The same checks on a value that is not a key of this section (an array element), named by
  // its full path. They return true when `out` was written.
  bool number_value(const nlohmann::json& v, const std::string& path, double min, double max, double& out);
  bool integer_value(const nlohmann::json& v, const std::string& path, std::int64_t min, std::int64_t max,
                     std::int64_t& out);
  bool unsigned_value(const nlohmann::json& v, const std::string& path, std::uint64_t min, std::uint64_t max,
                      std::uint64_t& out);
  bool numbers_value(const nlohmann::json& v, const std::string& path, std::size_t min_count, std::size_t max_count,
                     double min, double max, std::vector<double>& out);
  // The array at `key` if it has min_count..max_count elements, else nullptr ("K: must be an
  // array of ... `what`, got V" when present). For arrays of objects or of arrays.
  const nlohmann::json* array(std::string_view key, std::size_t min_count, std::size_t max_count,
                              std::string_view what);

  // The raw value at `key`, or nullptr when absent, not an object, or after an error.
  [[nodiscard]] const nlohmann::json* get(std::string_view key) const;
  [[nodiscard]] bool has(std::string_view key) const { return get(key) != nullptr; }
  [[nodiscard]] std::string path(std::string_view key) const { return join_key(path_, key); }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

  // Records "<path(key)>: <what>" unless an error is already recorded; fail_at takes a full path.
  void fail(std::string_view key, const std::string& what) { fail_at(path(key), what); }
  void fail_at(const std::string& full_path, const std::string& what);

  [[nodiscard]] bool ok() const noexcept { return !error_->has_value(); }
  [[nodiscard]] Status status() const;

 private:
  JsonSection(const nlohmann::json* j, std::string path, std::shared_ptr<std::optional<Error>> error, Names keys);
  void check_keys(Names keys);
  static std::string array_of(std::size_t min_count, std::size_t max_count, std::string_view what);

  const nlohmann::json* j_;  // nullptr: the section is absent
  std::string path_;
  std::shared_ptr<std::optional<Error>> error_;
};

template <typename Int>
JsonSection& JsonSection::integer(std::string_view key, std::type_identity_t<Int> min, std::type_identity_t<Int> max,
                                  Int& out) {
  static_assert(std::is_integral_v<Int> && !std::is_same_v<Int, bool>);
  const nlohmann::json* v = get(key);
  if (v == nullptr) return *this;
  if constexpr (std::is_unsigned_v<Int>) {
    std::uint64_t u = 0;
    if (unsigned_value(*v, path(key), min, max, u)) out = static_cast<Int>(u);
  } else {
    std::int64_t i = 0;
    if (integer_value(*v, path(key), min, max, i)) out = static_cast<Int>(i);
  }
  return *this;
}

template <typename Int>
JsonSection& JsonSection::integers(std::string_view key, std::size_t min_count, std::size_t max_count,
                                   std::type_identity_t<Int> min, std::type_identity_t<Int> max,
                                   std::vector<Int>& out) {
  static_assert(std::is_integral_v<Int> && !std::is_same_v<Int, bool>);
  const nlohmann::json* a = array(key, min_count, max_count, "integers");
  if (a == nullptr) return *this;
  std::vector<Int> values;
  for (std::size_t i = 0; i < a->size(); ++i) {
    std::int64_t v = 0;
    if (!integer_value((*a)[i], path(key) + "[" + std::to_string(i) + "]", static_cast<std::int64_t>(min),
                       static_cast<std::int64_t>(max), v)) {
      return *this;
    }
    values.push_back(static_cast<Int>(v));
  }
  out = std::move(values);
  return *this;
}

template <typename E>
JsonSection& JsonSection::choice(std::string_view key, E& out,
                                 std::initializer_list<std::pair<std::string_view, E>> options) {
  const nlohmann::json* v = get(key);
  if (v == nullptr) return *this;
  if (v->is_string()) {
    const auto& s = v->get_ref<const std::string&>();
    for (const auto& [name, value] : options) {
      if (s == name) {
        out = value;
        return *this;
      }
    }
  }
  std::string names;
  for (const auto& [name, value] : options) names += (names.empty() ? "" : ", ") + std::string(name);
  fail(key, "must be one of " + names + ", got " + show_json(*v));
  return *this;
}

}  // namespace grasp::session
