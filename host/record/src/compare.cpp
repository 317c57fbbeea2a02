#include "grasp/host_record/compare.hpp"

#include <algorithm>
#include <tuple>

#include "grasp/perception/similarity.hpp"

namespace grasp::host_record {

FrameComparison compare_detections(std::span<const Detection> recorded, std::span<const Detection> replayed,
                                   double min_iou) {
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    for (std::size_t j = 0; j < replayed.size(); ++j) {
      if (recorded[i].label != replayed[j].label) continue;
      const double v = perception::iou(recorded[i].box, replayed[j].box);
      if (v >= min_iou) pairs.emplace_back(v, i, j);
    }
  }
  // Highest IoU first; ties in index order, so the result does not depend on the sort.
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    return std::make_pair(std::get<1>(a), std::get<2>(a)) < std::make_pair(std::get<1>(b), std::get<2>(b));
  });
  std::vector<bool> rec_used(recorded.size()), rep_used(replayed.size());
  FrameComparison out;
  for (const auto& [v, i, j] : pairs) {
    if (rec_used[i] || rep_used[j]) continue;
    rec_used[i] = rep_used[j] = true;
    out.matched.emplace_back(i, j);
  }
  std::sort(out.matched.begin(), out.matched.end());
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    if (!rec_used[i]) out.missing.push_back(i);
  }
  for (std::size_t j = 0; j < replayed.size(); ++j) {
    if (!rep_used[j]) out.extra.push_back(j);
  }
  return out;
}

void ComparisonTotals::add(const FrameComparison& c, std::size_t n_recorded, std::size_t n_replayed) {
  ++frames;
  if (c.same()) ++same_frames;
  recorded += n_recorded;
  replayed += n_replayed;
  matched += c.matched.size();
  missing += c.missing.size();
  extra += c.extra.size();
}

}  // namespace grasp::host_record
