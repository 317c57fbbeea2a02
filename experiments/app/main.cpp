#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grasp/experiments/episode.hpp"

using namespace grasp;
using namespace grasp::experiments;

int main(int argc, char** argv) {
  CLI::App app{"grasp-bench"};
  std::string target = "brown block", level = "easy", latency = "paper";
  std::uint64_t seed = 1;
  bool sort = false;
  std::string dump;
  app.add_option("--dump", dump);
  app.add_option("--target", target);
  std::string query; app.add_option("--query", query);
  app.add_option("--level", level);
  app.add_option("--seed", seed);
  app.add_option("--latency", latency);
  app.add_flag("--sort", sort);
  int every_opt = 0; app.add_option("--every", every_opt);
  CLI11_PARSE(app, argc, argv);
  EpisodeSpec spec;
  spec.kind = sort ? EpisodeKind::kSort : EpisodeKind::kGraspLift;
  spec.target = target;
  spec.query = query;
  sim::parse_level(level, spec.level);
  spec.seed = seed;
  spec.latency = *latency_profile(latency);
  spec.on_progress = [](const Progress& p) {
    std::fprintf(stderr, "t=%7.2f %-9s target=%s (%.2f) S=%.2f placed=%u\n", p.t_s, p.state.c_str(), p.target.c_str(),
                 p.target_logit, p.similarity, p.placed);
  };
  spec.record_frames = !dump.empty();
  int every = 0, fi = 0;
  every = every_opt;
  if (!dump.empty()) spec.on_frame = [&](const KeyFrame& f) {
    if (every <= 0 || (fi++ % every) != 0) return;
    cv::Mat m(f.image.height, f.image.width, CV_8UC3, const_cast<std::uint8_t*>(f.image.rgb.data()));
    cv::Mat b; cv::cvtColor(m, b, cv::COLOR_RGB2BGR);
    for (auto& d : f.detections) {
      cv::rectangle(b, cv::Rect(int((d.box.cx - d.box.w/2)*b.cols), int((d.box.cy-d.box.h/2)*b.rows), int(d.box.w*b.cols), int(d.box.h*b.rows)), {0,255,0}, 2);
    }
    if (f.has_target) cv::circle(b, {int(f.target.cx*b.cols), int(f.target.cy*b.rows)}, 5, {0,0,255}, -1);
    cv::putText(b, f.state + " t=" + std::to_string(f.t_s), {5, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0,0,255});
    cv::imwrite(dump + "/a" + std::to_string(100000 + fi) + ".png", b);
  };
  auto r = run_episode(spec);
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.error().describe().c_str());
    return 1;
  }
  int k = 0;
  for (auto& f : r->key_frames) {
    cv::Mat m(f.image.height, f.image.width, CV_8UC3, f.image.rgb.data());
    cv::Mat b; cv::cvtColor(m, b, cv::COLOR_RGB2BGR);
    for (auto& d : f.detections) {
      cv::rectangle(b, cv::Rect(int((d.box.cx - d.box.w/2)*b.cols), int((d.box.cy-d.box.h/2)*b.rows), int(d.box.w*b.cols), int(d.box.h*b.rows)), {0,255,0}, 2);
      cv::putText(b, d.label + " " + std::to_string(d.logit).substr(0,4), {int((d.box.cx - d.box.w/2)*b.cols), int((d.box.cy-d.box.h/2)*b.rows)-3}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0,255,0});
    }
    cv::putText(b, f.label + " " + f.state + " t=" + std::to_string(f.t_s), {5, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0,0,255});
    cv::imwrite(dump + "/f" + std::to_string(k++) + ".png", b);
  }
  std::printf("%s %s: %s total=%.1fs rtt=%.2f inf95=%.2f frames=%u host=%.1fms wall=%.2fs det=%d al=%d gr=%d li=%d  placed=%zu/%zu S=%.2f\n",
              r->level.c_str(), r->target.c_str(), r->outcome.c_str(), r->total_s, r->network_mean_s, r->inference_p95_s,
              r->frames, r->host_ms_mean, r->wall_s, r->detected, r->aligned, r->grasped, r->lifted, r->placed_correctly,
              r->objects_of_interest, r->similarity_final);
}
