// grasp-host replay FILE.mcap [--config FILE] [--detector embedded|gdino] [--model FILE]
//                             [--iou 0.5] [--png DIR] [--png-max N] [--quiet]
// Runs the frames of a recorded session (grasp-host serve --record) through a detector with the
// queries of the task the robot was on, and compares each answer with the one recorded: per
// frame, matched / missing / extra detections (same label, IoU >= --iou), then a summary. With
// --png, the frames that differ are drawn (recorded matched green, missing red, extra orange).
// Exit 0 when the file was read (whatever the comparison), 1 on a read or detector error, 2 on
// bad flags.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "commands.hpp"
#include "detector_setup.hpp"
#include "grasp/host_link/serve_config.hpp"
#include "grasp/host_record/compare.hpp"
#include "grasp/host_record/recording_reader.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/render/render.hpp"
#include "grasp/render/report.hpp"
#include "serve_args.hpp"

namespace grasp::host {
namespace {

namespace hr = grasp::host_record;

struct ReplayArgs {
  std::string file;
  std::string config_path;
  std::string detector;
  std::string model;
  double min_iou = 0.5;
  std::string png_dir;
  int png_max = 50;
  bool quiet = false;
};

std::vector<std::string> task_queries(const std::optional<proto::TaskMsg>& task) {
  std::vector<std::string> q;
  if (!task) return q;
  std::unordered_set<std::string> seen;
  for (const auto& g : task->goal.groups) {
    if (!g.query.empty() && seen.insert(g.query).second) q.push_back(g.query);
  }
  return q;
}

Status write_comparison_png(const std::string& path, const image::RgbImage& rgb, const hr::RecordedFrame& f,
                            const std::vector<Detection>& now, const hr::FrameComparison& c,
                            const std::string& caption) {
  cv::Mat bgr = render::bgr_from_rgb(rgb);
  std::vector<render::LabeledBox> boxes;
  const auto& rec = f.recorded.detections;
  for (const auto& [i, j] : c.matched) boxes.push_back({rec[i].box, rec[i].label, {0, 200, 0}, rec[i].logit});
  for (auto i : c.missing) boxes.push_back({rec[i].box, "missing " + rec[i].label, {40, 40, 230}, rec[i].logit});
  for (auto j : c.extra) boxes.push_back({now[j].box, "extra " + now[j].label, {0, 150, 255}, now[j].logit});
  render::draw_boxes(bgr, boxes);
  cv::rectangle(bgr, {0, 0, bgr.cols, 18}, {0, 0, 0}, cv::FILLED);
  cv::putText(bgr, caption, {4, 13}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1, cv::LINE_AA);
  return render::write_png(bgr, path);
}

// The host config (--config, else /etc/grasp/host.json when it exists) with the detector flags.
Result<host_link::ServeConfig> replay_config(const ReplayArgs& a) {
  host_link::ServeConfig cfg;
  if (const std::string path = effective_config_path(a.config_path); !path.empty()) {
    auto c = host_link::load_serve_config(path);
    if (!c) return c.error();
    cfg = std::move(*c);
  }
  if (!a.detector.empty()) cfg.detector = a.detector;
  if (!a.model.empty() && a.detector.empty()) cfg.detector = "gdino";
  return cfg;
}

struct Replay {
  const ReplayArgs& a;
  perception::Detector& detector;
  image::JpegDecoder& jpeg;
  hr::ComparisonTotals totals;
  std::size_t per_camera[2] = {0, 0};
  std::optional<std::uint64_t> t0_us;
  int pngs = 0;
  image::RgbImage rgb;

  // One recorded frame: detect, compare, print, draw. Errors are the detector's.
  Status frame(const hr::RecordedFrame& f, const std::optional<proto::TaskMsg>& task) {
    if (!t0_us) t0_us = f.capture_time_us;
    if (auto s = jpeg.decode(f.jpeg, rgb); !s) {
      std::cerr << "grasp-host replay: frame " << f.recorded.frame_sequence << ": " << s.error().message << '\n';
      return {};
    }
    std::vector<Detection> now;
    if (const auto q = task_queries(task); !q.empty()) {
      auto d = detector.detect(rgb, q);
      if (!d) return make_error(d.error().code, "detector: " + d.error().message);
      now = std::move(*d);
    }
    const auto c = hr::compare_detections(f.recorded.detections, now, a.min_iou);
    totals.add(c, f.recorded.detections.size(), now.size());
    ++per_camera[f.camera == CameraId::kShelf ? 1 : 0];
    char line[256];
    std::snprintf(line, sizeof line,
                  "frame %u %s t=%.2fs: recorded %zu, replayed %zu: %zu matched, %zu missing, %zu extra",
                  f.recorded.frame_sequence, std::string(to_string(f.camera)).c_str(),
                  static_cast<double>(f.capture_time_us - *t0_us) / 1e6, f.recorded.detections.size(), now.size(),
                  c.matched.size(), c.missing.size(), c.extra.size());
    if (!a.quiet) std::printf("%s\n", line);
    if (a.png_dir.empty() || c.same() || pngs >= a.png_max) return {};
    const std::string path = a.png_dir + "/frame_" + std::to_string(f.recorded.frame_sequence) + "_" +
                             std::string(to_string(f.camera)) + ".png";
    if (auto s = write_comparison_png(path, rgb, f, now, c, line); !s) {
      std::cerr << "grasp-host replay: " << s.error().message << '\n';
    } else {
      ++pngs;
    }
    return {};
  }
};

int run_replay(const ReplayArgs& a) {
  auto cfg = replay_config(a);
  if (!cfg) {
    std::cerr << "grasp-host replay: " << cfg.error().message << '\n';
    return kExitUsage;
  }
  auto spec = detector_spec_from_config(*cfg, a.model);
  if (!spec) {
    std::cerr << "grasp-host replay: " << spec.error().message << '\n';
    return kExitUsage;
  }
  auto detector = make_detector(*spec);
  if (!detector) {
    std::cerr << "grasp-host replay: detector: " << detector.error().message << '\n';
    return kExitError;
  }
  auto reader = hr::RecordingReader::open(a.file);
  auto jpeg = image::JpegDecoder::create(cfg->server.jpeg_limits);
  if (!reader || !jpeg) {
    std::cerr << "grasp-host replay: " << (!reader ? reader.error().message : jpeg.error().message) << '\n';
    return kExitError;
  }
  if (!a.png_dir.empty()) std::filesystem::create_directories(a.png_dir);
  std::printf("replay %s: detector %s, match = same label and IoU >= %.2f\n", a.file.c_str(),
              std::string((*detector)->name()).c_str(), a.min_iou);
  Replay r{a, **detector, *jpeg};
  for (;;) {
    auto next = (*reader)->next();
    if (!next) {
      std::cerr << "grasp-host replay: " << a.file << ": " << next.error().message << '\n';
      return kExitError;
    }
    if (!*next) break;
    if (auto s = r.frame(**next, (*reader)->task()); !s) {
      std::cerr << "grasp-host replay: " << s.error().message << '\n';
      return kExitError;
    }
  }
  const auto& t = r.totals;
  std::printf(
      "summary: %zu frames (%zu effector, %zu shelf), %zu the same; detections recorded %zu, replayed %zu: %zu "
      "matched, %zu missing, %zu extra%s\n",
      t.frames, r.per_camera[0], r.per_camera[1], t.same_frames, t.recorded, t.replayed, t.matched, t.missing, t.extra,
      (*reader)->truncated() ? " (the recording is truncated)" : "");
  if (!a.png_dir.empty()) std::printf("%d pictures of the frames that differ in %s\n", r.pngs, a.png_dir.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner add_replay_command(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* sub = app.add_subcommand("replay", "Run a recorded session's frames through a detector; compare");
  sub->add_option("file", args->file, "a recording (grasp-host serve --record)")->required();
  sub->add_option("--config", args->config_path, "host JSON config for the detector settings");
  sub->add_option("--detector", args->detector, "embedded (default) or gdino")
      ->check(CLI::IsMember({"embedded", "gdino"}));
  sub->add_option("--model", args->model, "GroundingDINO TorchScript file (implies --detector gdino)");
  sub->add_option("--iou", args->min_iou, "a replayed box matches a recorded one at this IoU (default 0.5)")
      ->check(CLI::Range(0.01, 1.0));
  sub->add_option("--png", args->png_dir, "draw the frames that differ into this folder");
  sub->add_option("--png-max", args->png_max, "at most this many pictures (default 50)")->check(CLI::Range(0, 100000));
  sub->add_flag("--quiet", args->quiet, "only the summary, not one line per frame");
  return [args] { return run_replay(*args); };
}

}  // namespace grasp::host
