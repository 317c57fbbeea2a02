#pragma once
// Experiment output: CSV (one row per episode), Markdown tables with the paper's figures
// beside ours, a PNG chart, and a progress bar for stderr.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "grasp/experiments/episode.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::experiments {

// suite: "table1", "table2", "sorting" -- a column, so several suites can share one file.
Status write_csv(const std::filesystem::path& path, const std::string& suite,
                 const std::vector<EpisodeResult>& results);

std::string table1_markdown(const std::vector<EpisodeResult>& results);
std::string table2_markdown(const std::vector<EpisodeResult>& results);
std::string sorting_markdown(const std::vector<EpisodeResult>& results);

// Bars: Table I success per object and Table II success per configuration, ours beside the
// paper's. Either list may be empty (that panel is left out).
Status write_chart_png(const std::filesystem::path& path, const std::vector<EpisodeResult>& table1,
                       const std::vector<EpisodeResult>& table2, const std::vector<EpisodeResult>& sorting);

// "[#########.........]  45/140  table1 easy brown block: success" (no newline; caller writes '\r').
std::string progress_bar(std::size_t done, std::size_t total, const std::string& note, int width = 30);

}  // namespace grasp::experiments
