#include "grasp/perception/detector.hpp"

#include <algorithm>

#include "grasp/perception/similarity.hpp"

namespace grasp::perception {

void sort_by_logit(std::vector<Detection>& detections) {
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) { return a.logit > b.logit; });
}

std::vector<Detection> nms_per_label(std::vector<Detection> detections, double iou_threshold) {
  sort_by_logit(detections);
  std::vector<Detection> kept;
  kept.reserve(detections.size());
  for (auto& d : detections) {
    const bool suppressed = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
      return k.label == d.label && iou(k.box, d.box) > iou_threshold;
    });
    if (!suppressed) kept.push_back(std::move(d));
  }
  return kept;
}

}  // namespace grasp::perception
