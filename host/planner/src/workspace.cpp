#include "grasp/planner/workspace.hpp"

#include <algorithm>
#include <array>
#include <bit>

#include <nlohmann/json.hpp>

#include "grasp/session/json_reader.hpp"

namespace grasp::planner {
namespace {

constexpr std::array<const char*, 11> kCountWords = {"zero", "one",   "two",   "three", "four", "five",
                                                     "six",  "seven", "eight", "nine",  "ten"};

std::string count_word(unsigned n) { return n < kCountWords.size() ? kCountWords[n] : std::to_string(n); }

std::uint32_t all_mask(const WorkspaceLayout& layout) {
  const auto n = std::min(layout.shelves.size(), kMaxShelvesInMask);
  return n >= 32 ? 0xFFFFFFFFu : ((1u << n) - 1u);
}

const char* column_words(Column c) {
  switch (c) {
    case Column::kAll:
      return "";
    case Column::kLeft:
      return "left side";
    case Column::kRight:
      return "right side";
    case Column::kCentre:
      return "centre";
    case Column::kLeftHalf:
      return "left half";
    case Column::kRightHalf:
      return "right half";
  }
  return "";
}

Box inset_box(double x0, double x1, double y0, double y1, double margin) {
  // Never inset a cell away: keep at least half of each side.
  const double mx = std::min(margin, (x1 - x0) / 4.0);
  const double my = std::min(margin, (y1 - y0) / 4.0);
  x0 += mx;
  x1 -= mx;
  y0 += my;
  y1 -= my;
  return Box{(x0 + x1) / 2.0, (y0 + y1) / 2.0, x1 - x0, y1 - y0};
}

}  // namespace

Span column_span(const WorkspaceLayout& l, Column column) {
  const double width = l.x_max - l.x_min;
  const double mid = (l.x_min + l.x_max) / 2.0;
  const double half_centre = width * l.centre_fraction / 2.0;
  const bool exclude_centre = !l.exact_halves && l.centre_fraction > 0.0;
  switch (column) {
    case Column::kAll:
      return {l.x_min, l.x_max};
    case Column::kLeft:
      return {l.x_min, exclude_centre ? mid - half_centre : mid};
    case Column::kRight:
      return {exclude_centre ? mid + half_centre : mid, l.x_max};
    case Column::kCentre:
      // With no configured centre column, "centre" is the middle third.
      return l.centre_fraction > 0.0 ? Span{mid - half_centre, mid + half_centre}
                                     : Span{mid - width / 6.0, mid + width / 6.0};
    case Column::kLeftHalf:
      return {l.x_min, mid};
    case Column::kRightHalf:
      return {mid, l.x_max};
  }
  return {l.x_min, l.x_max};
}

std::string describe_shelves(const WorkspaceLayout& layout, std::uint32_t mask) {
  const unsigned n = static_cast<unsigned>(std::min(layout.shelves.size(), kMaxShelvesInMask));
  mask &= all_mask(layout);
  const unsigned count = static_cast<unsigned>(std::popcount(mask));
  if (count == 0) return "no shelf";
  if (count == 1) return layout.shelves[static_cast<unsigned>(std::countr_zero(mask))].name + " shelf";
  if (mask == all_mask(layout)) return count == 2 ? "both shelves" : "all shelves";
  const unsigned first = static_cast<unsigned>(std::countr_zero(mask));
  const unsigned last = 31u - static_cast<unsigned>(std::countl_zero(mask));
  const bool contiguous = (last - first + 1) == count;
  if (contiguous && first == 0) return "top " + count_word(count) + " shelves";
  if (contiguous && last == n - 1) return "bottom " + count_word(count) + " shelves";
  std::vector<std::string> names;
  for (unsigned i = 0; i < n; ++i) {
    if (mask & (1u << i)) names.push_back(layout.shelves[i].name);
  }
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += (i + 1 == names.size()) ? " and " : ", ";
    out += names[i];
  }
  return out + " shelves";
}

std::string describe_place(const WorkspaceLayout& layout, const Place& p) {
  std::string vertical;
  if (p.half == VerticalHalf::kTop) vertical = "top half";
  if (p.half == VerticalHalf::kBottom) vertical = "bottom half";
  const bool all = p.half == VerticalHalf::kNone && (p.shelves & all_mask(layout)) == all_mask(layout);
  if (p.half == VerticalHalf::kNone && !all) vertical = describe_shelves(layout, p.shelves);
  if (p.corner && p.half == VerticalHalf::kNone && std::popcount(p.shelves) == 1 &&
      (p.column == Column::kLeft || p.column == Column::kRight)) {
    const auto& name = layout.shelves[static_cast<unsigned>(std::countr_zero(p.shelves))].name;
    return name + (p.column == Column::kLeft ? " left" : " right") + " corner";
  }
  std::string col = column_words(p.column);
  if (col.empty()) return vertical.empty() ? describe_shelves(layout, p.shelves) : vertical;
  if (vertical.empty()) return col;
  return col + " of the " + vertical;
}

Region make_region(const WorkspaceLayout& layout, std::span<const Place> places) {
  Region r;
  bool first = true;
  const double unit_top = layout.shelves.empty() ? 0.0 : layout.shelves.front().y_min;
  const double unit_bottom = layout.shelves.empty() ? 1.0 : layout.shelves.back().y_max;
  auto add_cell = [&](double x0, double x1, double y0, double y1) {
    r.boxes.push_back(inset_box(x0, x1, y0, y1, layout.margin));
    if (first) {
      r.bounds = Bounds{x0, x1, y0, y1};
      first = false;
    } else {
      r.bounds.x_min = std::min(r.bounds.x_min, x0);
      r.bounds.x_max = std::max(r.bounds.x_max, x1);
      r.bounds.y_min = std::min(r.bounds.y_min, y0);
      r.bounds.y_max = std::max(r.bounds.y_max, y1);
    }
  };
  for (std::size_t k = 0; k < places.size(); ++k) {
    const Place& p = places[k];
    const Span xs = column_span(layout, p.column);
    if (p.half != VerticalHalf::kNone) {
      const double mid = (unit_top + unit_bottom) / 2.0;
      if (p.half == VerticalHalf::kTop)
        add_cell(xs.lo, xs.hi, unit_top, mid);
      else
        add_cell(xs.lo, xs.hi, mid, unit_bottom);
    } else {
      for (std::size_t i = 0; i < layout.shelves.size() && i < kMaxShelvesInMask; ++i) {
        if (p.shelves & (1u << i)) add_cell(xs.lo, xs.hi, layout.shelves[i].y_min, layout.shelves[i].y_max);
      }
    }
    if (k > 0) r.name += " and ";
    r.name += describe_place(layout, p);
  }
  return r;
}

Result<WorkspaceLayout> workspace_from_config(const nlohmann::json& config) {
  using nlohmann::json;
  WorkspaceLayout w = default_workspace();
  session::JsonSection s(config, "workspace",
                         {"shelves", "y_min", "y_max", "x_min", "x_max", "centre_fraction", "exact_halves", "margin"});
  // The same ranges as the wire format's (goal_state_from_json checks them again below, with
  // the shelf bands and the cross-field rules), so the config and the wire accept the same layouts.
  s.number("x_min", 0.0, 1.0, w.x_min)
      .number("x_max", 0.0, 1.0, w.x_max)
      .number("centre_fraction", 0.0, 0.9, w.centre_fraction)
      .boolean("exact_halves", w.exact_halves)
      .number("margin", 0.0, 0.2, w.margin);
  double y0 = 0.0, y1 = 1.0;
  s.number("y_min", 0.0, 1.0, y0).number("y_max", 0.0, 1.0, y1);
  json wj = to_json(GoalState{"", w, {}})["workspace"];
  if (const json* sh = s.get("shelves"); sh != nullptr && sh->is_number()) {
    std::int64_t n = 0;
    s.integer("shelves", 1, static_cast<std::int64_t>(kMaxShelves), n);
    if (s.ok() && !(y0 < y1)) {
      s.fail("y_max", "must be > " + s.path("y_min") + " (" + session::format_number(y0) + "), got " +
                          session::format_number(y1));
    }
    json bands = json::array();
    for (std::int64_t i = 0; i < n && s.ok(); ++i) {
      std::string name;
      if (n == 1)
        name = "only";
      else if (i == 0)
        name = "top";
      else if (i == n - 1)
        name = "bottom";
      else if (n == 3)
        name = "middle";
      else
        name = "shelf " + std::to_string(i + 1);
      const double a = y0 + (y1 - y0) * static_cast<double>(i) / static_cast<double>(n);
      const double b = y0 + (y1 - y0) * static_cast<double>(i + 1) / static_cast<double>(n);
      bands.push_back(json{{"name", name}, {"y_min", a}, {"y_max", b}});
    }
    wj["shelves"] = bands;
  } else if (sh != nullptr) {
    for (const char* k : {"y_min", "y_max"}) {
      if (s.has(k)) s.fail(k, "only allowed with a shelf count (shelf bands carry their own)");
    }
    wj["shelves"] = *sh;
  }
  if (auto st = s.status(); !st) return st.error();
  auto parsed = goal_state_from_json(json{{"instruction", ""}, {"workspace", wj}, {"groups", json::array()}});
  if (!parsed.ok()) return parsed.error();
  return parsed->workspace;
}

}  // namespace grasp::planner
