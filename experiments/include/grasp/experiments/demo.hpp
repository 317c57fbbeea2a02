#pragma once
// The demo report (`./grasp demo`, `grasp-bench demo`): one sorting episode, and a folder with
//   goal.png           the goal state as planned (host/render)
//   contact_sheet.png  annotated effector frames at key moments (first detection, ALIGN,
//                      APPROACH, GRASP, ...) plus the final shelf view
//   final_shelf.png    the final shelf-camera view with the goal regions and the detections over it
//   metrics.json       the episode's metrics, the goal state, and how it was run
// write_demo_report is the one code path for the folder, whichever way the episode was run.

#include <filesystem>
#include <functional>
#include <string>

#include "grasp/experiments/episode.hpp"

namespace grasp::experiments {

struct DemoOptions {
  std::string instruction = kPaperInstruction;
  std::uint64_t seed = 1;
  std::filesystem::path out_dir;  // empty: report/<UTC timestamp>/
  LatencyConfig latency = paper_latency();
  double time_limit_s = 1500.0;  // simulated; the same as the sorting suite
  sim::Physics physics = sim::Physics::kKinematic;
};

// How the episode was run, recorded in metrics.json ("in-process lockstep runner", ...).
Status write_demo_report(const EpisodeResult& result, const std::filesystem::path& dir, const std::string& mode);

// Runs the episode in-process and writes the report. Returns the report folder.
Result<std::filesystem::path> run_demo(const DemoOptions& options,
                                       const std::function<void(const Progress&)>& progress);

// "report/20261213T160102Z" under `root`.
std::filesystem::path timestamped_report_dir(const std::filesystem::path& root);

}  // namespace grasp::experiments
