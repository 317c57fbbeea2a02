#include "grasp/proto/goal.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

namespace grasp {
namespace {

using nlohmann::json;

// Tolerance for boxes touching the image border after float round trips.
constexpr double kEdgeTolerance = 1e-6;

std::string fmt_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

Error bad(const std::string& path, const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, path + ": " + what);
}

// Walks one JSON object, checking each field's type and range and naming the path on error.
// The first error wins; later reads become no-ops.
class Reader {
 public:
  [[nodiscard]] bool failed() const { return error_.has_value(); }
  [[nodiscard]] const Error& error() const { return *error_; }
  void fail(Error e) {
    if (!error_) error_ = std::move(e);
  }

  // Checks `j` is an object whose keys are exactly `keys`.
  bool object(const json& j, const std::string& path, std::initializer_list<std::string_view> keys) {
    if (failed()) return false;
    if (!j.is_object()) {
      fail(bad(path, std::string("must be an object, got ") + j.type_name()));
      return false;
    }
    for (const auto& [k, v] : j.items()) {
      if (std::find(keys.begin(), keys.end(), std::string_view(k)) == keys.end()) {
        fail(bad(join(path, k), "unknown field"));
        return false;
      }
    }
    for (auto k : keys) {
      if (!j.contains(std::string(k))) {
        fail(bad(join(path, std::string(k)), "missing"));
        return false;
      }
    }
    return true;
  }

  std::string text(const json& j, const std::string& path, std::size_t max_chars, bool allow_empty) {
    if (failed()) return {};
    if (!j.is_string()) {
      fail(bad(path, std::string("must be a string, got ") + j.type_name()));
      return {};
    }
    const auto& s = j.get_ref<const std::string&>();
    if (s.size() > max_chars) {
      fail(bad(path, "must be at most " + std::to_string(max_chars) + " characters, got " + std::to_string(s.size())));
      return {};
    }
    if (!allow_empty && s.empty()) {
      fail(bad(path, "must not be empty"));
      return {};
    }
    return s;
  }

  double number(const json& j, const std::string& path, double lo, double hi) {
    if (failed()) return 0.0;
    if (!j.is_number()) {
      fail(bad(path, std::string("must be a number, got ") + j.type_name()));
      return 0.0;
    }
    const double v = j.get<double>();
    if (!std::isfinite(v) || v < lo || v > hi) {
      fail(bad(path, "must be in [" + fmt_num(lo) + "," + fmt_num(hi) + "], got " + fmt_num(v)));
      return 0.0;
    }
    return v;
  }

  bool boolean(const json& j, const std::string& path) {
    if (failed()) return false;
    if (!j.is_boolean()) {
      fail(bad(path, std::string("must be a boolean, got ") + j.type_name()));
      return false;
    }
    return j.get<bool>();
  }

  bool array(const json& j, const std::string& path, std::size_t min_items, std::size_t max_items) {
    if (failed()) return false;
    if (!j.is_array()) {
      fail(bad(path, std::string("must be an array, got ") + j.type_name()));
      return false;
    }
    if (j.size() < min_items || j.size() > max_items) {
      fail(bad(path, "must have " + std::to_string(min_items) + " to " + std::to_string(max_items) + " items, got " +
                         std::to_string(j.size())));
      return false;
    }
    return true;
  }

  std::vector<std::string> words(const json& j, const std::string& path) {
    std::vector<std::string> out;
    if (!array(j, path, 0, kMaxWordsPerList)) return out;
    for (std::size_t i = 0; i < j.size(); ++i) {
      out.push_back(text(j[i], index(path, i), kMaxTextChars, false));
    }
    return out;
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static std::string index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

 private:
  std::optional<Error> error_;
};

json words_json(const std::vector<std::string>& w) { return json(w); }

json attributes_json(const Attributes& a) {
  return json{{"colours", words_json(a.colours)},
              {"materials", words_json(a.materials)},
              {"shapes", words_json(a.shapes)},
              {"sizes", words_json(a.sizes)},
              {"categories", words_json(a.categories)}};
}

json bounds_json(const Bounds& b) {
  return json{{"x_min", b.x_min}, {"x_max", b.x_max}, {"y_min", b.y_min}, {"y_max", b.y_max}};
}

Attributes read_attributes(Reader& r, const json& j, const std::string& path) {
  Attributes a;
  if (!r.object(j, path, {"colours", "materials", "shapes", "sizes", "categories"})) return a;
  a.colours = r.words(j["colours"], path + ".colours");
  a.materials = r.words(j["materials"], path + ".materials");
  a.shapes = r.words(j["shapes"], path + ".shapes");
  a.sizes = r.words(j["sizes"], path + ".sizes");
  a.categories = r.words(j["categories"], path + ".categories");
  return a;
}

Box read_box(Reader& r, const json& j, const std::string& path) {
  Box b;
  if (!r.array(j, path, 4, 4)) return b;
  b.cx = r.number(j[0], path + "[0]", 0.0, 1.0);
  b.cy = r.number(j[1], path + "[1]", 0.0, 1.0);
  b.w = r.number(j[2], path + "[2]", 0.0, 1.0);
  b.h = r.number(j[3], path + "[3]", 0.0, 1.0);
  if (r.failed()) return b;
  if (b.w <= 0.0 || b.h <= 0.0) {
    r.fail(bad(path, "width and height must be > 0, got " + fmt_num(b.w) + " x " + fmt_num(b.h)));
  } else if (b.x_min() < -kEdgeTolerance || b.x_max() > 1.0 + kEdgeTolerance || b.y_min() < -kEdgeTolerance ||
             b.y_max() > 1.0 + kEdgeTolerance) {
    r.fail(bad(path, "box must lie inside the image [0,1]x[0,1], spans x [" + fmt_num(b.x_min()) + "," +
                         fmt_num(b.x_max()) + "] y [" + fmt_num(b.y_min()) + "," + fmt_num(b.y_max()) + "]"));
  }
  return b;
}

Bounds read_bounds(Reader& r, const json& j, const std::string& path) {
  Bounds b;
  if (!r.object(j, path, {"x_min", "x_max", "y_min", "y_max"})) return b;
  b.x_min = r.number(j["x_min"], path + ".x_min", 0.0, 1.0);
  b.x_max = r.number(j["x_max"], path + ".x_max", 0.0, 1.0);
  b.y_min = r.number(j["y_min"], path + ".y_min", 0.0, 1.0);
  b.y_max = r.number(j["y_max"], path + ".y_max", 0.0, 1.0);
  if (r.failed()) return b;
  if (b.x_min > b.x_max)
    r.fail(bad(path, "x_min must be <= x_max, got " + fmt_num(b.x_min) + " > " + fmt_num(b.x_max)));
  if (b.y_min > b.y_max)
    r.fail(bad(path, "y_min must be <= y_max, got " + fmt_num(b.y_min) + " > " + fmt_num(b.y_max)));
  return b;
}

WorkspaceLayout read_workspace(Reader& r, const json& j, const std::string& path) {
  WorkspaceLayout w;
  if (!r.object(j, path, {"shelves", "x_min", "x_max", "centre_fraction", "exact_halves", "margin"})) return w;
  const json& shelves = j["shelves"];
  if (r.array(shelves, path + ".shelves", 1, kMaxShelves)) {
    for (std::size_t i = 0; i < shelves.size() && !r.failed(); ++i) {
      const std::string p = Reader::index(path + ".shelves", i);
      ShelfBand s;
      if (!r.object(shelves[i], p, {"name", "y_min", "y_max"})) break;
      s.name = r.text(shelves[i]["name"], p + ".name", kMaxTextChars, false);
      s.y_min = r.number(shelves[i]["y_min"], p + ".y_min", 0.0, 1.0);
      s.y_max = r.number(shelves[i]["y_max"], p + ".y_max", 0.0, 1.0);
      if (r.failed()) break;
      if (s.y_min >= s.y_max) {
        r.fail(bad(p, "y_min must be < y_max, got " + fmt_num(s.y_min) + " >= " + fmt_num(s.y_max)));
      } else if (!w.shelves.empty() && s.y_min < w.shelves.back().y_max - kEdgeTolerance) {
        r.fail(bad(p, "shelves must be ordered top to bottom without overlap: y_min " + fmt_num(s.y_min) +
                          " is above the previous shelf's y_max " + fmt_num(w.shelves.back().y_max)));
      }
      w.shelves.push_back(std::move(s));
    }
  }
  w.x_min = r.number(j["x_min"], path + ".x_min", 0.0, 1.0);
  w.x_max = r.number(j["x_max"], path + ".x_max", 0.0, 1.0);
  w.centre_fraction = r.number(j["centre_fraction"], path + ".centre_fraction", 0.0, 0.9);
  w.exact_halves = r.boolean(j["exact_halves"], path + ".exact_halves");
  w.margin = r.number(j["margin"], path + ".margin", 0.0, 0.2);
  if (!r.failed() && w.x_min >= w.x_max) {
    r.fail(bad(path, "x_min must be < x_max, got " + fmt_num(w.x_min) + " >= " + fmt_num(w.x_max)));
  }
  return w;
}

Group read_group(Reader& r, const json& j, const std::string& path) {
  Group g;
  if (!r.object(j, path, {"query", "attributes", "exclude", "region"})) return g;
  g.query = r.text(j["query"], path + ".query", kMaxTextChars, false);
  g.attributes = read_attributes(r, j["attributes"], path + ".attributes");
  g.exclude = r.words(j["exclude"], path + ".exclude");
  const std::string rp = path + ".region";
  const json& rj = j["region"];
  if (!r.object(rj, rp, {"name", "boxes", "bounds"})) return g;
  g.region.name = r.text(rj["name"], rp + ".name", kMaxTextChars, false);
  const json& boxes = rj["boxes"];
  if (r.array(boxes, rp + ".boxes", 1, kMaxBoxesPerRegion)) {
    for (std::size_t i = 0; i < boxes.size() && !r.failed(); ++i) {
      g.region.boxes.push_back(read_box(r, boxes[i], Reader::index(rp + ".boxes", i)));
    }
  }
  g.region.bounds = read_bounds(r, rj["bounds"], rp + ".bounds");
  return g;
}

}  // namespace

WorkspaceLayout default_workspace() {
  WorkspaceLayout w;
  w.shelves = {{"top", 0.0, 1.0 / 3.0}, {"middle", 1.0 / 3.0, 2.0 / 3.0}, {"bottom", 2.0 / 3.0, 1.0}};
  return w;
}

nlohmann::json to_json(const GoalState& goal) {
  json shelves = json::array();
  for (const auto& s : goal.workspace.shelves) {
    shelves.push_back(json{{"name", s.name}, {"y_min", s.y_min}, {"y_max", s.y_max}});
  }
  json groups = json::array();
  for (const auto& g : goal.groups) {
    json boxes = json::array();
    for (const auto& b : g.region.boxes) boxes.push_back(json::array({b.cx, b.cy, b.w, b.h}));
    groups.push_back(
        json{{"query", g.query},
             {"attributes", attributes_json(g.attributes)},
             {"exclude", words_json(g.exclude)},
             {"region",
              json{{"name", g.region.name}, {"boxes", std::move(boxes)}, {"bounds", bounds_json(g.region.bounds)}}}});
  }
  const auto& w = goal.workspace;
  return json{{"instruction", goal.instruction},
              {"workspace", json{{"shelves", std::move(shelves)},
                                 {"x_min", w.x_min},
                                 {"x_max", w.x_max},
                                 {"centre_fraction", w.centre_fraction},
                                 {"exact_halves", w.exact_halves},
                                 {"margin", w.margin}}},
              {"groups", std::move(groups)}};
}

Result<GoalState> goal_state_from_json(const nlohmann::json& j) {
  if (!j.is_object()) {
    return make_error(ErrorCode::kBadJson, std::string("goal state: must be an object, got ") + j.type_name());
  }
  Reader r;
  GoalState g;
  if (!r.object(j, "goal state", {"instruction", "workspace", "groups"})) return r.error();
  g.instruction = r.text(j["instruction"], "instruction", kMaxInstructionChars, true);
  g.workspace = read_workspace(r, j["workspace"], "workspace");
  const json& groups = j["groups"];
  if (r.array(groups, "groups", 0, kMaxGroups)) {
    for (std::size_t i = 0; i < groups.size() && !r.failed(); ++i) {
      g.groups.push_back(read_group(r, groups[i], Reader::index("groups", i)));
    }
  }
  if (r.failed()) return r.error();
  if (Status st = check_label_limits(g); !st) return st.error();
  return g;
}

Status check_label_limits(const GoalState& goal) {
  for (std::size_t i = 0; i < goal.groups.size(); ++i) {
    const std::size_t n = goal.groups[i].query.size();
    if (n <= kMaxLabelLength) continue;
    return make_error(ErrorCode::kTooLarge, "group " + std::to_string(i) + " query: " + std::to_string(n) +
                                                " bytes, the wire allows " + std::to_string(kMaxLabelLength));
  }
  return {};
}

namespace {

struct Scale {
  double x = 0.0;
  double y = 0.0;
};

void accumulate(const Box& b, Scale& s) {
  s.x = std::max({s.x, b.x_min(), b.x_max()});
  s.y = std::max({s.y, b.y_min(), b.y_max()});
}

bool needs_scaling(const Scale& s) { return (s.x > 1.0 || s.y > 1.0) && s.x > 0.0 && s.y > 0.0; }

void apply(Box& b, const Scale& s) {
  b.cx /= s.x;
  b.w /= s.x;
  b.cy /= s.y;
  b.h /= s.y;
}

}  // namespace

bool normalize_boxes(std::vector<Box>& boxes) {
  Scale s;
  for (const auto& b : boxes) accumulate(b, s);
  if (!needs_scaling(s)) return false;
  for (auto& b : boxes) apply(b, s);
  return true;
}

bool normalize_goal_boxes(GoalState& goal) {
  Scale s;
  for (const auto& g : goal.groups) {
    for (const auto& b : g.region.boxes) accumulate(b, s);
  }
  if (!needs_scaling(s)) return false;
  for (auto& g : goal.groups) {
    for (auto& b : g.region.boxes) apply(b, s);
    auto& bd = g.region.bounds;
    bd.x_min /= s.x;
    bd.x_max /= s.x;
    bd.y_min /= s.y;
    bd.y_max /= s.y;
  }
  return true;
}

}  // namespace grasp
