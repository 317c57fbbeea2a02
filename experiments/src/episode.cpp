// run_episode: build the backends, wire the firmware loop over them, run it, judge the result
// (episode_parts.hpp); and the Table II ablations.
#include "grasp/experiments/episode.hpp"

#include <chrono>

#include "episode_parts.hpp"
#include "grasp/experiments/stats.hpp"

namespace grasp::experiments {
namespace {

Ablation make_ablation(std::string name) {
  Ablation a;
  a.name = std::move(name);
  a.target_lock = false;           // the paper's system had no lock; only our full system keeps it
  a.latency_compensation = false;  // nor latency compensation
  return a;
}

void fill_latency(const detail::RunEnd& end, EpisodeResult& res) {
  res.network_mean_s = mean(end.rtt_ms) / 1000.0;
  res.inference_p95_s = percentile(end.infer_ms, 0.95) / 1000.0;
  res.inference_mean_s = mean(end.infer_ms) / 1000.0;
  res.host_ms_mean = mean(end.host_ms);
  res.host_ms_p95 = percentile(end.host_ms, 0.95);
}

}  // namespace

Ablation ablation_full() {
  Ablation a;
  a.name = "full";
  return a;
}
Ablation ablation_open_loop() {
  Ablation a = make_ablation("open_loop");
  a.open_loop = true;
  return a;
}
Ablation ablation_no_smoothing_deadband() {
  Ablation a = make_ablation("no_smoothing_deadband");
  a.no_smoothing_no_deadband = true;
  return a;
}
Ablation ablation_random_selection() {
  Ablation a = make_ablation("random_selection");
  a.selection = control::SelectionStrategy::kRandom;
  return a;
}
Ablation ablation_first_selection() {
  Ablation a = make_ablation("first_selection");
  a.selection = control::SelectionStrategy::kFirst;
  return a;
}

Ablation ablation_paper_system() {
  Ablation a = make_ablation("paper_system");
  a.fsm_extensions = false;
  return a;
}

Result<EpisodeResult> run_episode(const EpisodeSpec& spec, const PlaceCalibration* calibration) {
  const auto wall0 = std::chrono::steady_clock::now();
  EpisodeResult res;
  res.seed = spec.seed;
  res.level = std::string(sim::to_string(spec.level));
  res.config = spec.ablation.name;

  auto backends = detail::build_backends(spec, calibration, res);
  if (!backends) return backends.error();
  auto loop = detail::wire(*backends);
  if (!loop) return loop.error();
  auto end = detail::run_loop(spec, *backends, **loop, res);
  if (!end) return end.error();
  const Status judged = spec.kind == EpisodeKind::kGraspLift ? detail::judge_grasp_lift(*backends, *end, res)
                                                             : detail::judge_sort(*backends, *end, res);
  if (!judged) return judged.error();
  fill_latency(*end, res);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace grasp::experiments
