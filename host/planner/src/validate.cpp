#include "grasp/planner/validate.hpp"

#include <algorithm>
#include <cstdio>

namespace grasp::planner {
namespace {

using nlohmann::json;

constexpr double kTolerance = 1e-6;
constexpr int kMaxSchemaDepth = 32;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

Error schema_error(const std::string& path, const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, (path.empty() ? std::string("reply") : path) + ": " + what);
}

bool type_matches(const std::string& type, const json& v) {
  if (type == "object") return v.is_object();
  if (type == "array") return v.is_array();
  if (type == "string") return v.is_string();
  if (type == "number") return v.is_number();
  if (type == "integer") return v.is_number_integer() || v.is_number_unsigned();
  if (type == "boolean") return v.is_boolean();
  if (type == "null") return v.is_null();
  return false;
}

Status check(const json& root, const json& s0, const json& v, const std::string& path, int depth) {
  if (depth > kMaxSchemaDepth) return schema_error(path, "nested too deeply");
  const json* s = &s0;
  if (s->contains("$ref")) {
    const std::string ref = (*s)["$ref"].get<std::string>();
    const std::string prefix = "#/$defs/";
    if (!ref.starts_with(prefix) || !root.contains("$defs") || !root["$defs"].contains(ref.substr(prefix.size()))) {
      return make_error(ErrorCode::kInternal, "schema: unresolvable $ref " + ref);
    }
    s = &root["$defs"][ref.substr(prefix.size())];
  }
  if (s->contains("type")) {
    const json& t = (*s)["type"];
    bool ok = false;
    if (t.is_string())
      ok = type_matches(t.get<std::string>(), v);
    else if (t.is_array())
      ok = std::any_of(t.begin(), t.end(), [&](const json& x) { return type_matches(x.get<std::string>(), v); });
    if (!ok) return schema_error(path, "must be of type " + t.dump() + ", got " + v.type_name());
  }
  if (s->contains("enum")) {
    const json& e = (*s)["enum"];
    if (std::find(e.begin(), e.end(), v) == e.end()) return schema_error(path, "must be one of " + e.dump());
  }
  if (v.is_object()) {
    const json empty = json::object();
    const json& props = s->contains("properties") ? (*s)["properties"] : empty;
    if (s->contains("required")) {
      for (const auto& k : (*s)["required"]) {
        if (!v.contains(k.get<std::string>()))
          return schema_error(path.empty() ? k.get<std::string>() : path + "." + k.get<std::string>(), "missing");
      }
    }
    const bool closed = s->contains("additionalProperties") && (*s)["additionalProperties"] == false;
    for (const auto& [k, item] : v.items()) {
      std::string p = path;
      if (!p.empty()) p += ".";
      p += k;
      if (props.contains(k)) {
        if (auto st = check(root, props[k], item, p, depth + 1); !st.ok()) return st;
      } else if (closed) {
        return schema_error(p, "unknown field");
      }
    }
  }
  if (v.is_array() && s->contains("items")) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (auto st = check(root, (*s)["items"], v[i], path + "[" + std::to_string(i) + "]", depth + 1); !st.ok())
        return st;
    }
  }
  return {};
}

// Paper, Method B.2, on the raw reply: boxes in pixels are rescaled before range checks.
void normalize_reply(json& j) {
  std::vector<json*> boxes;
  std::vector<json*> bounds;
  for (auto& g : j["groups"]) {
    for (auto& b : g["region"]["boxes"]) {
      if (b.is_array() && b.size() == 4 &&
          std::all_of(b.begin(), b.end(), [](const json& x) { return x.is_number(); })) {
        boxes.push_back(&b);
      }
    }
    bounds.push_back(&g["region"]["bounds"]);
  }
  std::vector<Box> plain;
  plain.reserve(boxes.size());
  for (auto* b : boxes) plain.push_back(Box{(*b)[0], (*b)[1], (*b)[2], (*b)[3]});
  double max_x = 0.0;
  double max_y = 0.0;
  for (const auto& b : plain) {
    max_x = std::max({max_x, b.x_min(), b.x_max()});
    max_y = std::max({max_y, b.y_min(), b.y_max()});
  }
  if (!normalize_boxes(plain)) return;
  for (std::size_t i = 0; i < boxes.size(); ++i)
    *boxes[i] = json::array({plain[i].cx, plain[i].cy, plain[i].w, plain[i].h});
  for (auto* bd : bounds) {
    for (const char* k : {"x_min", "x_max"}) (*bd)[k] = (*bd)[k].get<double>() / max_x;
    for (const char* k : {"y_min", "y_max"}) (*bd)[k] = (*bd)[k].get<double>() / max_y;
  }
}

}  // namespace

const nlohmann::json& goal_schema() {
  static const json schema = json::parse(goal_schema_text());
  return schema;
}

Status check_schema(const nlohmann::json& schema, const nlohmann::json& value) {
  return check(schema, schema, value, "", 0);
}

Status validate_goal(const GoalState& goal, const WorkspaceLayout& layout) {
  if (goal.groups.empty()) return make_error(ErrorCode::kInvalidArgument, "groups: must name at least one group");
  if (Status st = check_label_limits(goal); !st) return st;
  if (layout.shelves.empty()) return make_error(ErrorCode::kInvalidArgument, "workspace.shelves: no shelves");
  const double y_top = layout.shelves.front().y_min;
  const double y_bottom = layout.shelves.back().y_max;
  for (std::size_t i = 0; i < goal.groups.size(); ++i) {
    const Group& g = goal.groups[i];
    const std::string gp = "groups[" + std::to_string(i) + "]";
    for (std::size_t k = 0; k < i; ++k) {
      if (goal.groups[k].query == g.query) {
        return make_error(ErrorCode::kInvalidArgument, gp + ".query: \"" + g.query + "\" repeats groups[" +
                                                           std::to_string(k) + "]; merge their regions");
      }
    }
    for (std::size_t b = 0; b < g.region.boxes.size(); ++b) {
      const Box& box = g.region.boxes[b];
      const std::string bp = gp + ".region.boxes[" + std::to_string(b) + "]";
      if (box.x_min() < layout.x_min - kTolerance || box.x_max() > layout.x_max + kTolerance ||
          box.y_min() < y_top - kTolerance || box.y_max() > y_bottom + kTolerance) {
        return make_error(ErrorCode::kInvalidArgument,
                          bp + ": outside the shelf unit x [" + num(layout.x_min) + "," + num(layout.x_max) + "] y [" +
                              num(y_top) + "," + num(y_bottom) + "]: spans x [" + num(box.x_min()) + "," +
                              num(box.x_max()) + "] y [" + num(box.y_min()) + "," + num(box.y_max()) + "]");
      }
      const Bounds& bd = g.region.bounds;
      if (!Bounds{bd.x_min - kTolerance, bd.x_max + kTolerance, bd.y_min - kTolerance, bd.y_max + kTolerance}.contains(
              box.cx, box.cy)) {
        return make_error(ErrorCode::kInvalidArgument,
                          bp + ": centre (" + num(box.cx) + "," + num(box.cy) + ") is outside the group's bounds");
      }
    }
  }
  return {};
}

std::string utf8_prefix(std::string_view s, std::size_t max_bytes) {
  if (s.size() <= max_bytes) return std::string(s);
  std::size_t n = max_bytes;
  // Back up over continuation bytes (10xxxxxx) to the lead byte of the cut sequence.
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0u) == 0x80u) --n;
  return std::string(s.substr(0, n));
}

namespace {

// Length of the valid UTF-8 sequence at s[i], or 0 (overlong forms, surrogates and code points
// above U+10FFFF are invalid, as nlohmann's parser and dumper see them).
std::size_t utf8_sequence_at(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size() || b(1) < lo || b(1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if ((b(k) & 0xC0u) != 0x80u) return 0;
  }
  return n;
}

}  // namespace

std::string utf8_excerpt(std::string_view s, std::size_t max_bytes) {
  std::string out;
  out.reserve(std::min(s.size(), max_bytes));
  std::size_t i = 0;
  while (i < s.size()) {
    const std::size_t n = utf8_sequence_at(s, i);
    const std::size_t take = n == 0 ? 1 : n;
    if (out.size() + take > max_bytes) break;
    if (n == 0) {
      out += '?';
    } else {
      out.append(s.substr(i, n));
    }
    i += take;
  }
  return out;
}

std::size_t json_nesting_depth(std::string_view text) {
  std::size_t depth = 0;
  std::size_t deepest = 0;
  bool in_string = false;
  bool escaped = false;
  for (char ch : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (ch == '\\')
        escaped = true;
      else if (ch == '"')
        in_string = false;
      continue;
    }
    if (ch == '"') {
      in_string = true;
    } else if (ch == '[' || ch == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

Result<GoalState> goal_from_reply(std::string_view content, std::string_view instruction,
                                  const WorkspaceLayout& layout) {
  if (content.size() > kMaxReplyContentBytes) {
    return make_error(ErrorCode::kTooLarge, "reply is " + std::to_string(content.size()) + " bytes: at most " +
                                                std::to_string(kMaxReplyContentBytes));
  }
  if (const auto depth = json_nesting_depth(content); depth > kMaxReplyDepth) {
    return make_error(ErrorCode::kTooLarge,
                      "reply nests " + std::to_string(depth) + " deep: at most " + std::to_string(kMaxReplyDepth));
  }
  json j = json::parse(content.begin(), content.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    const std::string head = utf8_excerpt(content, 80);
    return make_error(ErrorCode::kBadJson,
                      "reply is not JSON: \"" + head + (head.size() < content.size() ? "...\"" : "\""));
  }
  if (auto st = check_schema(goal_schema(), j); !st.ok()) return st.error();
  normalize_reply(j);
  j["instruction"] = std::string(instruction);
  j["workspace"] = to_json(GoalState{"", layout, {}})["workspace"];
  auto goal = goal_state_from_json(j);
  if (!goal.ok()) return goal.error();
  if (auto st = validate_goal(*goal, layout); !st.ok()) return st.error();
  return goal;
}

}  // namespace grasp::planner
