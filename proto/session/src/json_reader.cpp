#include "grasp/session/json_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

namespace grasp::session {

using nlohmann::json;

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const double mag = std::abs(v);
  // Fixed notation keeps 20000000 readable; scientific keeps 1e-09 short. Both are the
  // shortest text that reads back as exactly v.
  const auto fmt =
      (mag == 0.0 || (mag >= 1e-4 && mag < 1e15)) ? std::chars_format::fixed : std::chars_format::scientific;
  const auto r = std::to_chars(buf, buf + sizeof buf, v, fmt);
  if (r.ec != std::errc{}) return "?";
  return std::string(buf, r.ptr);
}

std::string show_json(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

std::string join_key(std::string_view prefix, std::string_view key) {
  std::string out(prefix);
  if (!out.empty() && !key.empty() && key.front() != '[') out += '.';
  out += key;
  return out;
}

bool Names::contains(std::string_view name) const noexcept {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

std::string Names::joined() const {
  std::string out;
  for (auto n : names_) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

JsonSection::JsonSection(const json& j, std::string path, Names keys)
    : JsonSection(&j, std::move(path), std::make_shared<std::optional<Error>>(), keys) {}

JsonSection::JsonSection(const json* j, std::string path, std::shared_ptr<std::optional<Error>> error, Names keys)
    : j_(j), path_(std::move(path)), error_(std::move(error)) {
  check_keys(keys);
}

void JsonSection::check_keys(Names keys) {
  if (!ok() || j_ == nullptr) return;
  if (!j_->is_object()) {
    fail_at(path_.empty() ? std::string("config") : path_, "must be an object, got " + show_json(*j_));
    return;
  }
  for (const auto& [key, value] : j_->items()) {
    if (keys.contains(key)) continue;
    fail(key, "unknown key (allowed: " + keys.joined() + ")");
    return;
  }
}

JsonSection JsonSection::section(std::string_view key, Names keys) const {
  return JsonSection(get(key), path(key), error_, keys);
}

JsonSection JsonSection::section_at(const json& v, std::string path, Names keys) const {
  return JsonSection(ok() ? &v : nullptr, std::move(path), error_, keys);
}

const json* JsonSection::get(std::string_view key) const {
  if (!ok() || j_ == nullptr || !j_->is_object()) return nullptr;
  const auto it = j_->find(key);
  return it == j_->end() ? nullptr : &*it;
}

void JsonSection::fail_at(const std::string& full_path, const std::string& what) {
  if (ok()) *error_ = make_error(ErrorCode::kInvalidArgument, full_path + ": " + what);
}

Status JsonSection::status() const {
  if (ok()) return {};
  return **error_;
}

JsonSection& JsonSection::required(std::string_view key) {
  if (ok() && j_ != nullptr && j_->is_object() && !j_->contains(key)) fail(key, "required");
  return *this;
}

bool JsonSection::number_value(const json& v, const std::string& p, double min, double max, double& out) {
  if (!ok()) return false;
  if (!v.is_number()) {
    fail_at(p, "must be a number, got " + show_json(v));
    return false;
  }
  const double d = v.get<double>();
  if (!(d >= min && d <= max)) {
    fail_at(p, "must be in [" + format_number(min) + ", " + format_number(max) + "], got " + format_number(d));
    return false;
  }
  out = d;
  return true;
}

bool JsonSection::integer_value(const json& v, const std::string& p, std::int64_t min, std::int64_t max,
                                std::int64_t& out) {
  if (!ok()) return false;
  if (!v.is_number_integer()) {
    fail_at(p, "must be an integer, got " + show_json(v));
    return false;
  }
  const bool too_big = v.is_number_unsigned() &&
                       v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::int64_t i = too_big ? 0 : v.get<std::int64_t>();
  if (too_big || i < min || i > max) {
    fail_at(p, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + show_json(v));
    return false;
  }
  out = i;
  return true;
}

bool JsonSection::unsigned_value(const json& v, const std::string& p, std::uint64_t min, std::uint64_t max,
                                 std::uint64_t& out) {
  if (!ok()) return false;
  if (!v.is_number_integer()) {
    fail_at(p, "must be an integer, got " + show_json(v));
    return false;
  }
  const bool negative = !v.is_number_unsigned() && v.get<std::int64_t>() < 0;
  const std::uint64_t u = negative ? 0 : v.get<std::uint64_t>();
  if (negative || u < min || u > max) {
    fail_at(p, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + show_json(v));
    return false;
  }
  out = u;
  return true;
}

std::string JsonSection::array_of(std::size_t min_count, std::size_t max_count, std::string_view what) {
  std::string n;
  if (min_count == max_count) {
    n = std::to_string(min_count);
  } else if (min_count == 0) {
    n = "at most " + std::to_string(max_count);
  } else {
    n = std::to_string(min_count) + " to " + std::to_string(max_count);
  }
  return "must be an array of " + n + " " + std::string(what);
}

bool JsonSection::numbers_value(const json& v, const std::string& p, std::size_t min_count, std::size_t max_count,
                                double min, double max, std::vector<double>& out) {
  if (!ok()) return false;
  if (!v.is_array() || v.size() < min_count || v.size() > max_count) {
    fail_at(p, array_of(min_count, max_count, "numbers") + ", got " + show_json(v));
    return false;
  }
  std::vector<double> values(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!number_value(v[i], p + "[" + std::to_string(i) + "]", min, max, values[i])) return false;
  }
  out = std::move(values);
  return true;
}

const json* JsonSection::array(std::string_view key, std::size_t min_count, std::size_t max_count,
                               std::string_view what) {
  const json* v = get(key);
  if (v == nullptr) return nullptr;
  if (!v->is_array() || v->size() < min_count || v->size() > max_count) {
    fail(key, array_of(min_count, max_count, what) + ", got " + show_json(*v));
    return nullptr;
  }
  return v;
}

JsonSection& JsonSection::number(std::string_view key, double min, double max, double& out) {
  if (const json* v = get(key)) number_value(*v, path(key), min, max, out);
  return *this;
}

JsonSection& JsonSection::boolean(std::string_view key, bool& out) {
  const json* v = get(key);
  if (v == nullptr) return *this;
  if (!v->is_boolean()) {
    fail(key, "must be true or false, got " + show_json(*v));
  } else {
    out = v->get<bool>();
  }
  return *this;
}

JsonSection& JsonSection::string(std::string_view key, std::size_t max_len, std::string& out, Empty empty) {
  const json* v = get(key);
  if (v == nullptr) return *this;
  if (!v->is_string()) {
    fail(key, "must be a string, got " + show_json(*v));
    return *this;
  }
  const auto& s = v->get_ref<const std::string&>();
  if (s.empty() && empty == Empty::kRejected) {
    fail(key, "must not be empty");
  } else if (s.size() > max_len) {
    fail(key, "must be at most " + std::to_string(max_len) + " characters, got " + std::to_string(s.size()));
  } else {
    out = s;
  }
  return *this;
}

JsonSection& JsonSection::choice(std::string_view key, std::string& out, Names names) {
  const json* v = get(key);
  if (v == nullptr) return *this;
  if (v->is_string() && names.contains(v->get_ref<const std::string&>())) {
    out = v->get<std::string>();
    return *this;
  }
  fail(key, "must be one of " + names.joined() + ", got " + show_json(*v));
  return *this;
}

JsonSection& JsonSection::numbers(std::string_view key, std::size_t min_count, std::size_t max_count, double min,
                                  double max, std::vector<double>& out) {
  if (const json* v = get(key)) numbers_value(*v, path(key), min_count, max_count, min, max, out);
  return *this;
}

}  // namespace grasp::session
