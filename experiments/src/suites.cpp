#include "grasp/experiments/suites.hpp"

#include <algorithm>

#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/sim_config.hpp"

#include <atomic>
#include <mutex>
#include <optional>
#include <thread>

namespace grasp::experiments {

const std::vector<PaperTable1Row>& paper_table1() {
  static const std::vector<PaperTable1Row> rows = {
      {"easy", "brown block", "Brown Block", 7},
      {"easy", "bubble wrap", "Bubble Wrap", 10},
      {"easy", "pink bottle", "Pink Bottle", 9},
      {"medium", "brown rectangular prism", "Brown Rect Prism", 8},
      {"medium", "yellow tape", "Yellow Tape", 8},
      {"medium", "letter T", "Letter 'T'", 7},
      {"hard", "black and yellow screwdriver", "Black & Yellow Screwdriver", 7},
      {"hard", "magenta marker", "Magenta Marker", 5},
      {"hard", "lime green scissors", "Lime Green Scissors", 5},
  };
  return rows;
}

const std::vector<PaperTable2Row>& paper_table2() {
  static const std::vector<PaperTable2Row> rows = {
      {"open_loop", "Open", "yes", "yes", "Logit", 4, 4.42, 5.50, 12.42},
      {"no_smoothing_deadband", "Closed", "-", "-", "Logit", 5, 4.10, 4.98, 7.07},
      {"random_selection", "Closed", "yes", "yes", "Rand", 3, 3.56, 3.38, 6.00},
      {"first_selection", "Closed", "yes", "yes", "First", 4, 3.54, 3.24, 4.13},
      {"full", "Closed", "yes", "yes", "Logit", 8, 3.54, 3.44, 4.04},
  };
  return rows;
}

const std::vector<std::string>& sorting_instructions() {
  static const std::vector<std::string> v = {
      kPaperInstruction,
      "Put the blue objects on the top shelf",
      "Put the metal things on the bottom shelf and the blue objects on the middle shelf",
      "Put the blue objects on the left side of the top shelf and the metal things on the right side of the bottom "
      "shelf",
  };
  return v;
}

namespace {

EpisodeSpec base_spec(const SuiteOptions& o) {
  EpisodeSpec s;
  s.latency = o.latency;
  s.detector = o.detector;
  s.physics = o.physics;
  s.time_limit_s = o.time_limit_s;
  return s;
}

}  // namespace

std::vector<EpisodeSpec> table1_specs(const SuiteOptions& o) {
  std::vector<Ablation> configs = {ablation_full()};
  if (o.table1_paper_system) configs.push_back(ablation_paper_system());
  std::vector<EpisodeSpec> out;
  for (const auto& a : configs) {
    std::uint64_t cell = 0;
    for (const auto& row : paper_table1()) {
      ++cell;
      for (int i = 0; i < o.trials; ++i) {
        EpisodeSpec s = base_spec(o);
        s.kind = EpisodeKind::kGraspLift;
        sim::parse_level(row.level, s.level);
        s.target = row.object;
        s.ablation = a;
        // The same scenes for both systems: only the configuration differs.
        s.seed = o.seed + static_cast<std::uint64_t>(i) + 1000 * cell;
        out.push_back(std::move(s));
      }
    }
  }
  return out;
}

std::vector<EpisodeSpec> table2_specs(const SuiteOptions& o) {
  const std::vector<Ablation> configs = {ablation_open_loop(), ablation_no_smoothing_deadband(),
                                         ablation_random_selection(), ablation_first_selection(), ablation_full()};
  const std::vector<std::string> objects = {"brown rectangular prism", "yellow tape", "letter T"};
  std::vector<EpisodeSpec> out;
  for (const auto& a : configs) {
    for (int i = 0; i < o.trials; ++i) {
      EpisodeSpec s = base_spec(o);
      s.kind = EpisodeKind::kGraspLift;
      s.level = sim::Level::kMedium;
      s.target = objects[static_cast<std::size_t>(i) % objects.size()];
      s.ablation = a;
      // The same scenes for every configuration: only the configuration differs.
      s.seed = o.seed + static_cast<std::uint64_t>(i) + 50000;
      out.push_back(std::move(s));
    }
  }
  return out;
}

std::vector<EpisodeSpec> sorting_specs(const SuiteOptions& o) {
  std::vector<EpisodeSpec> out;
  const int trials = std::max(1, o.trials / 2);
  std::uint64_t cell = 0;
  for (const auto& instr : sorting_instructions()) {
    ++cell;
    for (int i = 0; i < trials; ++i) {
      EpisodeSpec s = base_spec(o);
      s.kind = EpisodeKind::kSort;
      s.level = sim::Level::kMedium;
      s.instruction = instr;
      s.ablation = ablation_full();
      s.time_limit_s = o.sort_time_limit_s;
      s.seed = o.seed + static_cast<std::uint64_t>(i) + 90000 + 1000 * cell;
      out.push_back(std::move(s));
    }
  }
  return out;
}

Result<std::vector<EpisodeResult>> run_suite(
    const std::vector<EpisodeSpec>& specs, int jobs,
    const std::function<void(std::size_t, std::size_t, const EpisodeResult&)>& progress) {
  std::vector<std::optional<EpisodeResult>> results(specs.size());
  std::optional<Error> first_error;
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  // Sort episodes calibrate once: the homography depends only on the world config.
  std::optional<PlaceCalibration> calibration;
  for (const auto& s : specs) {
    if (s.kind == EpisodeKind::kSort) {
      auto c = calibrate_in_sim(experiment_world_config());
      if (!c) return c.error();
      calibration = c->calibration;
      break;
    }
  }
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= specs.size()) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (first_error) return;
      }
      auto r = run_episode(specs[i], calibration ? &*calibration : nullptr);
      std::lock_guard<std::mutex> lock(mu);
      if (!r) {
        if (!first_error) first_error = r.error();
        return;
      }
      results[i] = std::move(*r);
      ++done;
      if (progress) progress(done, specs.size(), *results[i]);
    }
  };
  const int n = std::max(1, std::min<int>(jobs, static_cast<int>(specs.size())));
  std::vector<std::thread> threads;
  for (int t = 1; t < n; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (first_error) return *first_error;
  std::vector<EpisodeResult> out;
  out.reserve(results.size());
  for (auto& r : results) out.push_back(std::move(*r));
  return out;
}

}  // namespace grasp::experiments
