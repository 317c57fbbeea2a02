#pragma once
// The paper's experiments as lists of episodes, a parallel runner, and their tables.
//
//   Table I   3 levels x 3 objects x N trials (paper: N = 10), kGraspLift, our full system and
//             (table1_paper_system) the paper's own system on the same scenes;
//   Table II  5 configurations x N trials (paper: N = 10) on the medium level (distractors, so
//             target selection matters), cycling through the level's three objects;
//   sorting   multi-object multi-region instructions (the paper's future work), N trials each.
// Trial i of a cell gets seed = base_seed + i (and a per-cell salt), so a cell is reproducible
// on its own and cells do not share scenes.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "grasp/experiments/episode.hpp"

namespace grasp::experiments {

struct SuiteOptions {
  int trials = 10;
  std::uint64_t seed = 1;
  int jobs = 2;
  LatencyConfig latency = paper_latency();
  SceneDetectorConfig detector;
  double time_limit_s = 240.0;
  double sort_time_limit_s = 1500.0;
  bool table1_paper_system = true;  // Table I also runs ablation_paper_system() on the same seeds
  sim::Physics physics = sim::Physics::kKinematic;
};

// Paper figures, for the tables.
struct PaperTable1Row {
  const char* level;
  const char* object;  // sim catalogue name
  const char* paper_name;
  int successes;  // out of 10
};
const std::vector<PaperTable1Row>& paper_table1();

struct PaperTable2Row {
  const char* config;  // Ablation::name
  const char* loop;
  const char* smoothing;
  const char* deadband;
  const char* selection;
  int successes;  // out of 10
  double network_s, inference_s, total_s;
};
const std::vector<PaperTable2Row>& paper_table2();

// The sorting instructions (the paper's example first).
const std::vector<std::string>& sorting_instructions();

std::vector<EpisodeSpec> table1_specs(const SuiteOptions& o);
std::vector<EpisodeSpec> table2_specs(const SuiteOptions& o);
std::vector<EpisodeSpec> sorting_specs(const SuiteOptions& o);

// Runs the episodes on `jobs` threads; results keep the order of `specs`. An episode that fails
// to run (an error, not a failed trial) aborts the suite with that error. `progress` (optional)
// is called from worker threads, serialized, after each episode.
Result<std::vector<EpisodeResult>> run_suite(
    const std::vector<EpisodeSpec>& specs, int jobs,
    const std::function<void(std::size_t done, std::size_t total, const EpisodeResult&)>& progress = {});

}  // namespace grasp::experiments
