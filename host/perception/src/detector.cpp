#include "grasp/perception/detector.hpp"

#include <algorithm>
#include <numeric>

#include "grasp/perception/similarity.hpp"

namespace grasp::perception {
namespace {

// Indices of `detections`, highest logit first (stable).
std::vector<std::size_t> by_logit(const std::vector<Detection>& detections) {
  std::vector<std::size_t> order(detections.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return detections[a].logit > detections[b].logit; });
  return order;
}

// The detections whose `keep` flag is set, in their input order.
std::vector<Detection> kept_in_order(std::vector<Detection>& detections, const std::vector<bool>& keep) {
  std::vector<Detection> out;
  out.reserve(detections.size());
  for (std::size_t i = 0; i < detections.size(); ++i)
    if (keep[i]) out.push_back(std::move(detections[i]));
  return out;
}

}  // namespace

std::vector<Result<std::vector<Detection>>> Detector::detect_batch(
    std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries) {
  std::vector<Result<std::vector<Detection>>> out;
  out.reserve(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (images.size() != queries.size() || images[i] == nullptr) {
      out.emplace_back(make_error(ErrorCode::kInvalidArgument, "detect_batch: one image and one query list per frame"));
    } else {
      out.push_back(detect(*images[i], queries[i]));
    }
  }
  return out;
}

void sort_by_logit(std::vector<Detection>& detections) {
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) { return a.logit > b.logit; });
}

void keep_highest(std::vector<Detection>& detections, std::size_t n) {
  if (detections.size() <= n) return;
  const auto order = by_logit(detections);
  std::vector<bool> keep(detections.size(), false);
  for (std::size_t k = 0; k < n; ++k) keep[order[k]] = true;
  detections = kept_in_order(detections, keep);
}

std::vector<Detection> nms_per_label(std::vector<Detection> detections, double iou_threshold) {
  std::vector<bool> keep(detections.size(), false);
  std::vector<std::size_t> kept;
  kept.reserve(detections.size());
  for (const std::size_t i : by_logit(detections)) {
    const Detection& d = detections[i];
    const bool suppressed = std::any_of(kept.begin(), kept.end(), [&](std::size_t k) {
      return detections[k].label == d.label && iou(detections[k].box, d.box) > iou_threshold;
    });
    if (suppressed) continue;
    keep[i] = true;
    kept.push_back(i);
  }
  return kept_in_order(detections, keep);
}

}  // namespace grasp::perception
