#include "grasp/experiments/demo.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "grasp/render/render.hpp"
#include "grasp/render/report.hpp"

namespace grasp::experiments {
namespace {

cv::Mat to_bgr(const image::RgbImage& img) { return render::bgr_from_rgb(img); }

cv::Mat annotate(const KeyFrame& k, const GoalState& goal) {
  return render::annotate_frame(to_bgr(k.image), {k.detections, &goal, k.has_target, k.target,
                                                  render::key_frame_caption(k.t_s, k.state, k.label)});
}

cv::Mat final_shelf_view(const EpisodeResult& r) {
  char caption[160];
  std::snprintf(caption, sizeof caption, "final shelf view: S=%.2f, placement check %s, %zu/%zu placed",
                r.similarity_final, r.placement_check ? "passed" : "failed", r.placed_correctly, r.objects_of_interest);
  cv::Mat shelf = to_bgr(r.final_shelf);
  auto v = render::shelf_view_with_goal(shelf, r.goal, r.final_shelf_detections, caption);
  return v ? *v : shelf;
}

cv::Mat contact_sheet(const EpisodeResult& r, const cv::Mat& final_view) {
  std::vector<cv::Mat> tiles;
  for (const auto& k : r.key_frames) {
    if (k.image.width > 0) tiles.push_back(annotate(k, r.goal));
  }
  if (!final_view.empty()) tiles.push_back(final_view);
  return render::contact_sheet(tiles);
}

nlohmann::json metrics_json(const EpisodeResult& r, const std::string& mode) {
  nlohmann::json j;
  j["mode"] = mode;
  j["instruction"] = r.query;
  j["seed"] = r.seed;
  j["detector"] = r.detector;
  j["success"] = r.success;
  j["outcome"] = r.outcome;
  j["final_state"] = r.final_state;
  j["objects_of_interest"] = r.objects_of_interest;
  j["placed_correctly"] = r.placed_correctly;
  j["misplaced"] = r.misplaced;
  j["placed_by_fsm"] = r.placed_by_fsm;
  j["similarity_final"] = r.similarity_final;
  j["placement_check"] = r.placement_check;
  j["sim_time_s"] = r.total_s;
  j["network_mean_s"] = r.network_mean_s;
  j["inference_p95_s"] = r.inference_p95_s;
  j["host_detector_ms_mean"] = r.host_ms_mean;
  j["host_detector_ms_p95"] = r.host_ms_p95;
  j["effector_frames"] = r.frames;
  j["shelf_frames"] = r.shelf_frames;
  j["wall_s"] = r.wall_s;
  j["trajectory_hash"] = std::to_string(r.trajectory_hash);
  j["goal"] = to_json(r.goal);
  nlohmann::json dets = nlohmann::json::array();
  for (const auto& d : r.final_shelf_detections) {
    dets.push_back({{"label", d.label}, {"box", {d.box.cx, d.box.cy, d.box.w, d.box.h}}, {"logit", d.logit}});
  }
  j["final_shelf_detections"] = dets;
  return j;
}

}  // namespace

std::filesystem::path timestamped_report_dir(const std::filesystem::path& root) {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return root / "report" / buf;
}

Status write_demo_report(const EpisodeResult& r, const std::filesystem::path& dir, const std::string& mode) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::kIo, "cannot create " + dir.string() + ": " + ec.message());
  auto goal_pic = render::render_goal(r.goal);
  if (!goal_pic) return goal_pic.error();
  if (auto s = render::write_png(*goal_pic, (dir / "goal.png").string()); !s) return s;
  cv::Mat final_view;
  if (r.final_shelf.width > 0) {
    final_view = final_shelf_view(r);
    if (auto s = render::write_png(final_view, (dir / "final_shelf.png").string()); !s) return s;
  }
  if (auto s = render::write_png(contact_sheet(r, final_view), (dir / "contact_sheet.png").string()); !s) return s;
  std::ofstream f(dir / "metrics.json");
  f << metrics_json(r, mode).dump(2) << '\n';
  if (!f) return make_error(ErrorCode::kIo, "cannot write " + (dir / "metrics.json").string());
  return {};
}

Result<std::filesystem::path> run_demo(const DemoOptions& options,
                                       const std::function<void(const Progress&)>& progress) {
  EpisodeSpec spec;
  spec.kind = EpisodeKind::kSort;
  spec.seed = options.seed;
  spec.level = sim::Level::kMedium;
  spec.instruction = options.instruction;
  spec.latency = options.latency;
  spec.time_limit_s = options.time_limit_s;
  spec.physics = options.physics;
  spec.record_frames = true;
  spec.on_progress = progress;
  auto r = run_episode(spec);
  if (!r) return r.error();
  const std::filesystem::path dir =
      options.out_dir.empty() ? timestamped_report_dir(std::filesystem::current_path()) : options.out_dir;
  if (auto s = write_demo_report(*r, dir,
                                 "in-process lockstep runner (grasp-bench demo): sim World + firmware "
                                 "TaskController + host detector/similarity/planner, latency profile '" +
                                     options.latency.name + "'");
      !s) {
    return s.error();
  }
  return dir;
}

}  // namespace grasp::experiments
