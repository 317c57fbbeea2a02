// grasp-fw calibrate-shelf: the shelf-image -> gantry homography from jogged points or from a
// marker board in a snapshot, through app::fit_shelf (the code path grasp-bench calibrate uses).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "calibration_verbs.hpp"
#include "cmd_common.hpp"
#include "grasp/app/shelf_fit.hpp"
#include "grasp/calib/shelf_inputs.hpp"
#include "grasp/image/file.hpp"

namespace grasp::app::verbs {
namespace {

// The fixed axis of jogged points must be one depth: the plane the homography describes.
constexpr double kMaxFixedSpread_m = 0.005;

Result<std::string> read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, path + ": cannot read the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool parse_size(const std::string& s, std::uint32_t& w, std::uint32_t& h) {
  unsigned a = 0, b = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%u%c%u%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X') || a == 0 || b == 0)
    return false;
  w = a;
  h = b;
  return true;
}

struct Inputs {
  std::vector<calib::Correspondence> points;
  std::vector<std::string> labels;
  ShelfFitOptions fit;
};

Result<Inputs> points_inputs(const ShelfOptions& o, const ToolConfig& cfg) {
  Inputs in;
  std::uint32_t w = cfg.fw.shelf_camera.capture.width, h = cfg.fw.shelf_camera.capture.height;
  if (!o.image_size.empty() && !parse_size(o.image_size, w, h))
    return make_error(ErrorCode::kInvalidArgument, "--image-size: must be WxH, got \"" + o.image_size + "\"");
  auto text = read_text(o.points);
  if (!text) return text.error();
  auto pts = calib::parse_jogged_points(*text, w, h, in.fit.plane_axes, in.fit.fixed_axis);
  if (!pts) return make_error(pts.error().code, o.points + ": " + pts.error().message);
  if (pts->fixed_spread_m > kMaxFixedSpread_m) {
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("{}: {} differs by {:.1f} mm between the points; record them all at one depth "
                                  "(the placing {}), within {:.0f} mm",
                                  o.points, in.fit.fixed_axis, 1000.0 * pts->fixed_spread_m, in.fit.fixed_axis,
                                  1000.0 * kMaxFixedSpread_m));
  }
  in.fit.fixed_m = pts->fixed_m;
  in.points = std::move(pts->points);
  in.labels = std::move(pts->labels);
  fmt::print("points: {} from {} (image {}x{}, {} = {:.1f} mm)\n", in.points.size(), o.points, w, h, in.fit.fixed_axis,
             1000.0 * in.fit.fixed_m);
  return in;
}

Result<Inputs> board_inputs(const ShelfOptions& o) {
  Inputs in;
  auto text = read_text(o.board);
  if (!text) return text.error();
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, o.board + ": not valid JSON");
  auto layout = calib::board_layout_from_json(j);
  if (!layout) return make_error(layout.error().code, o.board + ": " + layout.error().message);
  image::DecodeLimits limits;
  limits.allow_progressive = true;  // a snapshot from a user's tool, not the camera stream
  auto img = image::read_image_file(o.image, limits);
  if (!img) return img.error();
  std::string summary;
  auto pts = board_points(*img, *layout, summary);
  if (!pts) return pts.error();
  fmt::print("{}", summary);
  in.points = std::move(*pts);
  in.fit.plane_axes = layout->plane_axes;
  in.fit.fixed_axis = layout->fixed_axis;
  in.fit.fixed_m = layout->fixed_m;
  return in;
}

}  // namespace

int run_calibrate_shelf(const ShelfOptions& o) {
  const bool by_points = !o.points.empty(), by_board = !o.image.empty() || !o.board.empty();
  if (by_points == by_board || (by_board && (o.image.empty() || o.board.empty()))) {
    fmt::print(stderr, "calibrate-shelf: give either --points FILE or both --image SNAPSHOT and --board FILE\n");
    return kExitUsage;
  }
  if (o.merge && !o.out.empty()) {
    fmt::print(stderr, "calibrate-shelf: --out and --merge exclude each other\n");
    return kExitUsage;
  }
  auto cfg = load_tool_config(o.config_path, "config");
  if (!cfg) {
    fmt::print(stderr, "{}\n", cfg.error().message);
    return kExitUsage;
  }
  auto in = by_points ? points_inputs(o, *cfg) : board_inputs(o);
  if (!in) {
    fmt::print(stderr, "calibrate-shelf: {}\n", in.error().message);
    return kExitUsage;
  }
  in->fit.method = o.method == "ransac" ? ShelfFitMethod::kRansac
                   : o.method == "dlt"  ? ShelfFitMethod::kDlt
                                        : ShelfFitMethod::kAuto;
  in->fit.ransac_threshold_mm = o.ransac_threshold_mm;
  auto fit = fit_shelf(in->points, in->fit);
  if (!fit) {
    fmt::print(stderr, "calibrate-shelf: {}\n", fit.error().message);
    return kExitUsage;
  }
  fmt::print("{}", describe(*fit, in->labels));
  const nlohmann::json section = {{"calibration", calib::to_json(fit->calibration)}};
  std::string err;
  if (o.merge) {
    nlohmann::json file = cfg->file;
    file["calibration"] = section["calibration"];
    if (!rewrite_config(o.config_path, file.dump(2) + "\n", err)) {
      fmt::print(stderr, "calibrate-shelf: {}\n", err);
      return kExitRuntime;
    }
    fmt::print("merged calibration into {} (previous file: {}.bak)\n", o.config_path, o.config_path);
  } else if (!o.out.empty()) {
    if (!write_file_atomic(o.out, section.dump(2) + "\n", err)) {
      fmt::print(stderr, "calibrate-shelf: {}\n", err);
      return kExitRuntime;
    }
    fmt::print("wrote calibration to {}\n", o.out);
  } else {
    fmt::print("{}\n", section.dump(2));
  }
  return kExitOk;
}

}  // namespace grasp::app::verbs
