// grasp-bench: the paper's experiments, sim calibration and the demo report, in-process.
//   grasp-bench experiment table1|table2|sorting|all [--trials N] [--seed S] [--out DIR] [--jobs 2]
//   grasp-bench episode --target "pink bottle" --level easy [--config full] [--json]
//   grasp-bench calibrate [--out FILE] [--points-out FILE] [--method auto|ransac|dlt] [--ransac-threshold-mm 20]
//   [--board VIEW.png] grasp-bench demo ["instruction"] [--out DIR] [--seed S]
// Exit codes: 0 ok, 1 run error, 2 usage error.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "calibrate_command.hpp"
#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/demo.hpp"
#include "grasp/experiments/episode.hpp"
#include "grasp/experiments/fw_sim_config.hpp"
#include "grasp/experiments/report.hpp"
#include "grasp/experiments/sim_config.hpp"
#include "grasp/experiments/sort_score.hpp"
#include "grasp/experiments/suites.hpp"

using namespace grasp;
using namespace grasp::experiments;
namespace fs = std::filesystem;

namespace {

int fail(const std::string& what) {
  std::fprintf(stderr, "grasp-bench: %s\n", what.c_str());
  return 1;
}

Result<Ablation> parse_ablation(const std::string& name) {
  for (const auto& a : {ablation_full(), ablation_open_loop(), ablation_no_smoothing_deadband(),
                        ablation_random_selection(), ablation_first_selection(), ablation_paper_system()}) {
    if (a.name == name) return a;
  }
  return make_error(ErrorCode::kInvalidArgument,
                    "--config: must be full, open_loop, no_smoothing_deadband, random_selection, first_selection or "
                    "paper_system");
}

nlohmann::json result_json(const EpisodeResult& r) {
  return {{"seed", r.seed},
          {"level", r.level},
          {"target", r.target},
          {"query", r.query},
          {"config", r.config},
          {"detector", r.detector},
          {"success", r.success},
          {"outcome", r.outcome},
          {"detected", r.detected},
          {"aligned", r.aligned},
          {"grasped", r.grasped},
          {"lifted", r.lifted},
          {"final_state", r.final_state},
          {"total_s", r.total_s},
          {"first_detection_s", r.first_detection_s},
          {"aligned_s", r.aligned_s},
          {"network_mean_s", r.network_mean_s},
          {"inference_p95_s", r.inference_p95_s},
          {"host_ms_mean", r.host_ms_mean},
          {"frames", r.frames},
          {"objects_of_interest", r.objects_of_interest},
          {"placed_correctly", r.placed_correctly},
          {"misplaced", r.misplaced},
          {"similarity_final", r.similarity_final},
          {"placement_check", r.placement_check},
          {"trajectory_hash", std::to_string(r.trajectory_hash)},
          {"wall_s", r.wall_s}};
}

struct Common {
  int trials = 10;
  std::uint64_t seed = 1;
  int jobs = 2;
  std::string latency = "paper";
  std::string detector = "hybrid";
  bool jpeg = false;
  bool no_noise = false;
  std::string physics = "kinematic";
};

Result<SuiteOptions> suite_options(const Common& c) {
  SuiteOptions o;
  o.trials = c.trials;
  o.seed = c.seed;
  o.jobs = c.jobs;
  auto lat = latency_profile(c.latency);
  if (!lat) return lat.error();
  o.latency = *lat;
  if (!parse_detector_mode(c.detector, o.detector.mode)) {
    return make_error(ErrorCode::kInvalidArgument, "--detector: must be hybrid, embedded or oracle");
  }
  o.detector.jpeg_roundtrip = c.jpeg;
  o.detector.noise = !c.no_noise;
  auto physics = sim::parse_physics(c.physics);
  if (!physics) return make_error(ErrorCode::kInvalidArgument, "--" + physics.error().message);
  if (*physics == sim::Physics::kMujoco && !sim::mujoco_available())
    return make_error(ErrorCode::kInvalidArgument, "--physics mujoco: this grasp-bench was built without MuJoCo");
  o.physics = *physics;
  return o;
}

int run_experiments(const std::string& which, const Common& c, const fs::path& out_dir) {
  auto opts = suite_options(c);
  if (!opts) return fail(opts.error().message);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return fail("cannot create " + out_dir.string() + ": " + ec.message());
  const fs::path csv = out_dir / "results.csv";
  fs::remove(csv, ec);

  struct Suite {
    std::string name;
    std::vector<EpisodeSpec> specs;
    std::vector<EpisodeResult> results;
  };
  std::vector<Suite> suites;
  if (which == "table1" || which == "all") suites.push_back({"table1", table1_specs(*opts), {}});
  if (which == "table2" || which == "all") suites.push_back({"table2", table2_specs(*opts), {}});
  if (which == "sorting" || which == "all") suites.push_back({"sorting", sorting_specs(*opts), {}});
  if (suites.empty()) {
    std::fprintf(stderr, "grasp-bench experiment: unknown experiment '%s' (table1, table2, sorting, all)\n",
                 which.c_str());
    return 2;
  }
  std::size_t total = 0;
  for (const auto& s : suites) total += s.specs.size();
  std::size_t base = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const bool tty = isatty(fileno(stderr)) != 0;
  for (auto& s : suites) {
    auto r = run_suite(s.specs, opts->jobs, [&](std::size_t done, std::size_t, const EpisodeResult& e) {
      const std::string note =
          s.name + " " + e.level + " " + (e.target.empty() ? e.query : e.target) + " [" + e.config + "]: " + e.outcome;
      std::fprintf(stderr, "%s%s%s", tty ? "\r\033[K" : "", progress_bar(base + done, total, note).c_str(),
                   tty ? "" : "\n");
      std::fflush(stderr);
    });
    if (!r) return fail(s.name + ": " + r.error().describe());
    s.results = std::move(*r);
    base += s.specs.size();
    if (auto st = write_csv(csv, s.name, s.results); !st) return fail(st.error().message);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (tty) std::fprintf(stderr, "\n");

  std::vector<EpisodeResult> t1, t2, so;
  std::string md = "# GRASP experiments (simulated)\n\n";
  md += "Latency profile `" + opts->latency.name + "`, detector `" + c.detector + "`" +
        (c.jpeg ? " with JPEG round trip" : "") + (c.physics == "mujoco" ? ", MuJoCo physics" : "") +
        (c.no_noise ? ", no error injection" : ", error injection per level") + ", " + std::to_string(c.trials) +
        " trials per cell, seed " + std::to_string(c.seed) + ", " + std::to_string(opts->jobs) + " jobs, " +
        std::to_string(static_cast<int>(wall_s)) + " s wall.\n\n";
  for (auto& s : suites) {
    if (s.name == "table1") {
      t1 = s.results;
      md += "## Table I: closed-loop grasping by difficulty\n\n" + table1_markdown(t1) + "\n";
    } else if (s.name == "table2") {
      t2 = s.results;
      md += "## Table II: ablations (medium level)\n\n" + table2_markdown(t2) + "\n";
    } else {
      so = s.results;
      md += "## Full sorting (the paper's future work)\n\n" + sorting_markdown(so) + "\n";
    }
  }
  std::ofstream(out_dir / "results.md") << md;
  if (auto st = write_chart_png(out_dir / "chart.png", t1, t2, so); !st) return fail(st.error().message);
  std::cout << md;
  std::fprintf(stderr, "grasp-bench: %zu episodes in %.1f s wall; wrote %s/{results.csv,results.md,chart.png}\n", total,
               wall_s, out_dir.string().c_str());
  return 0;
}

void print_progress(const Progress& p) {
  std::fprintf(stderr, "[demo] t=%7.1fs  %-9s target=%-22s S=%s placed=%u\n", p.t_s, p.state.c_str(),
               p.target.empty() ? "-" : p.target.c_str(),
               p.similarity < 0 ? "  - " : (std::to_string(p.similarity).substr(0, 4)).c_str(), p.placed);
}

struct EpisodeArgs {
  std::string target = "pink bottle";
  std::string level = "easy";
  std::string query;
  std::string config = "full";
  std::string instruction;
  bool as_json = false;
  bool verbose = false;
  double time_limit_s = 240.0;
};

void print_episode(const EpisodeSpec& spec, const EpisodeResult& r) {
  std::printf("%s %s [%s]: %s  total %.1fs  network %.2fs  inference p95 %.2fs  frames %u  host %.1f ms  wall %.2fs\n",
              r.level.c_str(), r.target.empty() ? r.query.c_str() : r.target.c_str(), r.config.c_str(),
              r.outcome.c_str(), r.total_s, r.network_mean_s, r.inference_p95_s, r.frames, r.host_ms_mean, r.wall_s);
  if (spec.kind == EpisodeKind::kSort) {
    std::printf("  placed correctly %zu/%zu, misplaced %zu, S %.2f, placement check %s\n", r.placed_correctly,
                r.objects_of_interest, r.misplaced, r.similarity_final, r.placement_check ? "passed" : "failed");
  }
}

int run_episode_command(const EpisodeArgs& a, const Common& common) {
  EpisodeSpec spec;
  if (!a.instruction.empty()) {
    spec.kind = EpisodeKind::kSort;
    spec.instruction = a.instruction;
  }
  spec.target = a.target;
  spec.query = a.query;
  if (!sim::parse_level(a.level, spec.level)) return fail("--level: must be easy, medium or hard");
  auto ab = parse_ablation(a.config);
  if (!ab) return fail(ab.error().message);
  spec.ablation = *ab;
  auto so = suite_options(common);
  if (!so) return fail(so.error().message);
  spec.seed = common.seed;
  spec.latency = so->latency;
  spec.detector = so->detector;
  spec.time_limit_s = a.time_limit_s;
  spec.physics = so->physics;
  if (a.verbose) spec.on_progress = print_progress;
  auto r = run_episode(spec);
  if (!r) return fail(r.error().describe());
  if (a.as_json) {
    std::cout << result_json(*r).dump(2) << '\n';
  } else {
    print_episode(spec, *r);
  }
  return 0;
}

int run_sim_config_command(const FwSimConfigOptions& sc_opts, const std::string& sc_out,
                           const std::string& sc_host_out) {
  auto j = firmware_sim_config(sc_opts);
  if (!j) return fail(j.error().describe());
  if (!sc_host_out.empty()) {
    auto h = host_sim_config(sc_opts);
    if (!h) return fail(h.error().describe());
    std::ofstream hf(sc_host_out);
    hf << h->dump(2) << '\n';
    if (!hf) return fail("cannot write " + sc_host_out);
  }
  if (sc_out.empty()) {
    std::cout << j->dump(2) << '\n';
    return 0;
  }
  std::ofstream f(sc_out);
  f << j->dump(2) << '\n';
  if (!f) return fail("cannot write " + sc_out);
  return 0;
}

int run_score_command(const std::string& score_metrics, const std::string& score_sim) {
  auto read = [](const std::string& path) {
    std::ifstream f(path);
    return f ? nlohmann::json::parse(f, nullptr, false) : nlohmann::json(nlohmann::json::value_t::discarded);
  };
  nlohmann::json m = read(score_metrics);
  if (m.is_discarded() || !m.is_object() || !m.contains("goal"))
    return fail(score_metrics + ": not a task report's metrics.json");
  const nlohmann::json sr = read(score_sim);
  if (sr.is_discarded()) return fail(score_sim + ": not valid JSON");
  auto goal = goal_state_from_json(m["goal"]);
  if (!goal) return fail(score_metrics + ": goal: " + goal.error().message);
  auto objects = objects_from_sim_result(sr);
  if (!objects) return fail(score_sim + ": " + objects.error().message);
  auto s = score_sort(*goal, *objects);
  if (!s) return fail(s.error().describe());
  m["ground_truth"] = to_json(*s);
  m["ground_truth"]["sim_time_s"] = sr.value("sim_time_s", 0.0);
  m["ground_truth"]["trajectory_hash"] = sr.value("trajectory_hash", std::string());
  std::ofstream f(score_metrics);
  f << m.dump(2) << '\n';
  if (!f) return fail("cannot write " + score_metrics);
  std::printf("%s: %zu/%zu objects of interest placed correctly, %zu misplaced, %.0f s simulated\n",
              s->success ? "success" : "incomplete", s->placed_correctly, s->objects_of_interest, s->misplaced,
              sr.value("sim_time_s", 0.0));
  return 0;
}

int run_demo_command(const std::string& demo_instruction, const std::string& demo_out, const Common& common) {
  DemoOptions o;
  o.instruction = demo_instruction;
  o.seed = common.seed;
  o.out_dir = demo_out;
  auto lat = latency_profile(common.latency);
  if (!lat) return fail(lat.error().message);
  o.latency = *lat;
  auto so = suite_options(common);
  if (!so) return fail(so.error().message);
  o.physics = so->physics;
  std::fprintf(stderr, "[demo] in-process lockstep run: \"%s\"\n", o.instruction.c_str());
  auto dir = run_demo(o, print_progress);
  if (!dir) return fail(dir.error().describe());
  std::ifstream mf(*dir / "metrics.json");
  const auto m = nlohmann::json::parse(mf, nullptr, false);
  if (!m.is_discarded()) {
    std::fprintf(
        stderr,
        "[demo] %s: %d/%d objects placed correctly, S=%.2f, placement check %s, %.0f s simulated, %.1f s wall\n",
        m.value("outcome", "?").c_str(), m.value("placed_correctly", 0), m.value("objects_of_interest", 0),
        m.value("similarity_final", 0.0), m.value("placement_check", false) ? "passed" : "failed",
        m.value("sim_time_s", 0.0), m.value("wall_s", 0.0));
  }
  std::printf("%s\n", dir->string().c_str());
  return 0;
}

}  // namespace

// CLI11 throws outside CLI11_PARSE only for a mistake in the option set-up (a duplicate name),
// where terminating with its message is the right outcome; parse errors are handled by it.
// NOLINTNEXTLINE(bugprone-exception-escape)
int main(int argc, char** argv) {
  CLI::App app{"grasp-bench: the paper's experiments, sim calibration and the demo report (in-process simulator)"};
  app.require_subcommand(1);
  Common common;
  auto add_common = [&](CLI::App* sub) {
    sub->add_option("--seed", common.seed, "base seed");
    sub->add_option("--latency", common.latency, "latency profile: paper | lan | zero")->capture_default_str();
    sub->add_option("--detector", common.detector, "hybrid | embedded | oracle")->capture_default_str();
    sub->add_flag("--jpeg", common.jpeg, "JPEG-encode and decode every frame, as over the link");
    sub->add_flag("--no-noise", common.no_noise, "no detector error injection");
    sub->add_option("--physics", common.physics, "the sim's physics: kinematic | mujoco")->capture_default_str();
  };

  auto* exp = app.add_subcommand("experiment", "run table1 | table2 | sorting | all");
  std::string which;
  std::string out = "experiments-out";
  exp->add_option("which", which, "table1 | table2 | sorting | all")->required();
  exp->add_option("--trials", common.trials, "trials per cell (paper: 10)")->check(CLI::Range(1, 1000));
  exp->add_option("--out", out, "output folder")->capture_default_str();
  exp->add_option("--jobs", common.jobs, "parallel episodes")->check(CLI::Range(1, 64))->capture_default_str();
  add_common(exp);

  auto* ep = app.add_subcommand("episode", "run one episode and print its metrics");
  EpisodeArgs ea;
  ep->add_option("--target", ea.target, "object to grasp (sim catalogue name)")->capture_default_str();
  ep->add_option("--level", ea.level, "easy | medium | hard")->capture_default_str();
  ep->add_option("--query", ea.query, "detector query (default: the target's name)");
  ep->add_option("--config", ea.config,
                 "full | open_loop | no_smoothing_deadband | random_selection | first_selection | paper_system")
      ->capture_default_str();
  ep->add_option("--sort", ea.instruction, "run a sorting episode with this instruction instead");
  ep->add_option("--time-limit", ea.time_limit_s, "simulated seconds");
  ep->add_flag("--json", ea.as_json, "print the metrics as JSON");
  ep->add_flag("-v,--verbose", ea.verbose, "print state changes on stderr");
  add_common(ep);
  auto* cal = app.add_subcommand("calibrate", "fit the shelf-image -> gantry homography from rendered markers");
  std::string cal_out, cal_points, cal_method = "auto";
  double cal_threshold_mm = SimCalibrationOptions{}.ransac_threshold_mm;
  std::string cal_board_png;
  cal->add_option("--out", cal_out, "write {\"calibration\": ...} (the firmware config section) to this file");
  cal->add_option("--points-out", cal_points, "write the detected markers as a grasp-fw calibrate-shelf points file");
  cal->add_option("--method", cal_method, "auto (RANSAC when built with OpenCV calib3d), ransac or dlt")
      ->check(CLI::IsMember({"auto", "ransac", "dlt"}));
  cal->add_option("--ransac-threshold-mm", cal_threshold_mm, "RANSAC inlier distance on the shelf, mm")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  cal->add_option("--board", cal_board_png,
                  "calibrate from an ArUco board drawn into the shelf view instead; write the view (PNG) here "
                  "and the board layout next to it (FILE.board.json)");

  auto* sc = app.add_subcommand("sim-config", "write the grasp-fw config for `grasp-fw run --backend sim`");
  FwSimConfigOptions sc_opts;
  std::string sc_out;
  sc->add_option("--out", sc_out, "write the config here (default: stdout)");
  std::string sc_host_out;
  sc->add_option("--host-out", sc_host_out, "also write the matching grasp-host serve config (planner workspace) here");
  sc->add_option("--reply-latency-ms", sc_opts.reply_latency_ms, "lockstep: capture -> reply, simulated")
      ->check(CLI::Range(0, 60000))
      ->capture_default_str();
  sc->add_option("--sim-seed", sc_opts.sim_seed, "the sim world's scenario seed")->capture_default_str();

  auto* score = app.add_subcommand("score", "score a daemon run's task report against the sim's ground truth");
  std::string score_metrics, score_sim;
  score
      ->add_option("--metrics", score_metrics,
                   "the report's metrics.json (grasp-host serve --report); updated in place")
      ->required();
  score->add_option("--sim-result", score_sim, "grasp-fw run --sim-result file")->required();

  auto* demo = app.add_subcommand("demo", "run the paper's instruction (or yours) and write the demo report");
  std::string demo_instruction = kPaperInstruction, demo_out;
  demo->add_option("instruction", demo_instruction, "instruction")->capture_default_str();
  demo->add_option("--out", demo_out, "report folder (default report/<timestamp>)");
  add_common(demo);

  CLI11_PARSE(app, argc, argv);

  if (*exp) return run_experiments(which, common, out);
  if (*ep) return run_episode_command(ea, common);
  if (*cal) return run_calibrate_command(cal_out, cal_points, cal_method, cal_threshold_mm, cal_board_png);
  if (*sc) return run_sim_config_command(sc_opts, sc_out, sc_host_out);
  if (*score) return run_score_command(score_metrics, score_sim);
  if (*demo) return run_demo_command(demo_instruction, demo_out, common);
  return 2;
}
