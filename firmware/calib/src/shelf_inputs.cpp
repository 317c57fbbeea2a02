#include "grasp/calib/shelf_inputs.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "gantry_axes.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::calib {
namespace {

using nlohmann::json;
using session::format_number;

constexpr double kAny = std::numeric_limits<double>::max();

void parse_markers(session::JsonSection& s, BoardLayout& b) {
  const json* m = s.array("markers", 1, 1024, "markers");
  if (m == nullptr) return;
  std::set<int> seen;
  for (std::size_t i = 0; i < m->size() && s.ok(); ++i) {
    const std::string p = s.path("markers") + "[" + std::to_string(i) + "]";
    session::JsonSection e = s.section_at((*m)[i], p, {"id", "center_m"});
    BoardMarker bm;
    std::vector<double> c;
    e.required("id").integer("id", 0, 1023, bm.id).required("center_m").numbers("center_m", 2, 2, -kAny, kAny, c);
    if (!e.ok()) break;
    if (!seen.insert(bm.id).second) {
      e.fail("id", "must be unique, got " + std::to_string(bm.id) + " twice");
      break;
    }
    bm.center_m = {c[0], c[1]};
    b.markers.push_back(bm);
  }
}

// One points-file line to a correspondence; `where` names the line in errors.
Status parse_point_line(const json& j, const std::string& where, std::uint32_t image_w, std::uint32_t image_h,
                        const std::array<std::string, 2>& plane_axes, std::string_view fixed_axis, Correspondence& out,
                        double& fixed, std::string& label) {
  session::JsonSection s(j, where, {"label", "t_ms", "pose", "pulses_us", "pixel", "uv"});
  s.string("label", 256, label);
  s.required("pose");
  const json* pose = s.get("pose");
  if (pose != nullptr && pose->is_object()) {
    for (const std::string_view axis : {std::string_view(plane_axes[0]), std::string_view(plane_axes[1]), fixed_axis}) {
      if (!pose->contains(axis) || !(*pose)[std::string(axis)].is_number())
        s.fail_at(s.path("pose") + "." + std::string(axis), "required (a number, metres)");
    }
  } else if (pose != nullptr) {
    s.fail("pose", "must be an object, got " + session::show_json(*pose));
  }
  std::vector<double> px, uv;
  s.numbers("pixel", 2, 2, 0.0, 100000.0, px).numbers("uv", 2, 2, 0.0, 1.0, uv);
  if (!s.ok()) return s.status();
  if (px.empty() && uv.empty()) {
    s.fail("pixel", "required: mark where the marker is in the shelf snapshot (\"pixel\": [u, v] or \"uv\": [u, v])");
    return s.status();
  }
  if (!px.empty()) {
    if (image_w == 0 || image_h == 0) {
      s.fail("pixel", "needs the snapshot's size (--image-size WxH), or give \"uv\" normalized");
      return s.status();
    }
    if (px[0] > image_w || px[1] > image_h) {
      s.fail("pixel", "must be inside the " + std::to_string(image_w) + "x" + std::to_string(image_h) +
                          " image, got [" + format_number(px[0]) + ", " + format_number(px[1]) + "]");
      return s.status();
    }
    uv = {px[0] / image_w, px[1] / image_h};
  }
  out.image = {uv[0], uv[1]};
  out.plane_m = {(*pose)[plane_axes[0]].get<double>(), (*pose)[plane_axes[1]].get<double>()};
  fixed = (*pose)[std::string(fixed_axis)].get<double>();
  return {};
}

}  // namespace

Result<BoardLayout> board_layout_from_json(const json& j) {
  BoardLayout b;
  session::JsonSection s(j, "board", {"dictionary", "marker_size_m", "plane_axes", "fixed_axis", "fixed_m", "markers"});
  s.choice("dictionary", b.dictionary, kArucoDictionaries).number("marker_size_m", 0.0, 1.0, b.marker_size_m);
  detail::parse_gantry_axes(s, b.plane_axes, b.fixed_axis);
  s.required("fixed_m").number("fixed_m", -10.0, 10.0, b.fixed_m).required("markers");
  parse_markers(s, b);
  if (auto st = s.status(); !st) return st.error();
  return b;
}

std::vector<Eigen::Vector2d> board_marker_points_m(const BoardLayout& layout, const BoardMarker& marker) {
  if (!(layout.marker_size_m > 0.0)) return {marker.center_m};
  const double h = 0.5 * layout.marker_size_m;
  const Eigen::Vector2d c = marker.center_m;
  return {c + Eigen::Vector2d(-h, h), c + Eigen::Vector2d(h, h), c + Eigen::Vector2d(h, -h),
          c + Eigen::Vector2d(-h, -h)};
}

Result<JoggedPoints> parse_jogged_points(std::string_view text, std::uint32_t image_w, std::uint32_t image_h,
                                         const std::array<std::string, 2>& plane_axes, std::string_view fixed_axis) {
  JoggedPoints out;
  double lo = kAny, hi = -kAny, sum = 0.0;
  std::size_t line_no = 0;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    ++line_no;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || line[first] == '#') continue;
    const std::string where = "line " + std::to_string(line_no);
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      return make_error(ErrorCode::kBadJson, where + ": must be one JSON object per line");
    Correspondence c;
    double fixed = 0.0;
    std::string label;
    if (auto st = parse_point_line(j, where, image_w, image_h, plane_axes, fixed_axis, c, fixed, label); !st)
      return st.error();
    out.points.push_back(c);
    out.labels.push_back(label.empty() ? where : label);
    lo = std::min(lo, fixed);
    hi = std::max(hi, fixed);
    sum += fixed;
  }
  if (!out.points.empty()) {
    out.fixed_m = sum / static_cast<double>(out.points.size());
    out.fixed_spread_m = hi - lo;
  }
  return out;
}

}  // namespace grasp::calib
