#pragma once
// How a detector's answer on a recorded frame compares with the answer that was recorded: a
// replayed detection matches a recorded one of the same label when their IoU is at least
// min_iou, pairs taken greedily from the highest IoU down, each detection in at most one pair.
// Pure logic.
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "grasp/proto/scene.hpp"

namespace grasp::host_record {

struct FrameComparison {
  std::vector<std::pair<std::size_t, std::size_t>> matched;  // (recorded index, replayed index)
  std::vector<std::size_t> missing;                          // recorded, not found again
  std::vector<std::size_t> extra;                            // replayed, not recorded
  [[nodiscard]] bool same() const noexcept { return missing.empty() && extra.empty(); }
};

FrameComparison compare_detections(std::span<const Detection> recorded, std::span<const Detection> replayed,
                                   double min_iou = 0.5);

struct ComparisonTotals {
  std::size_t frames = 0;
  std::size_t same_frames = 0;
  std::size_t recorded = 0;
  std::size_t replayed = 0;
  std::size_t matched = 0;
  std::size_t missing = 0;
  std::size_t extra = 0;
  void add(const FrameComparison& c, std::size_t n_recorded, std::size_t n_replayed);
};

}  // namespace grasp::host_record
