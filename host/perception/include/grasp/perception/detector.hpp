#pragma once
// The open-vocabulary detector interface.
//
// Contract (the paper relies on it): every returned Detection has
//   - label: exactly one of `queries` (byte-for-byte), never anything else;
//   - box:   [cx, cy, w, h] normalized to the input image, (0,0) top-left;
//   - logit: a confidence in [0, 1].
// Detections are sorted by logit, highest first.
//
// Lifecycle: create (backend-specific static create()) -> detect() per frame -> destroy.
// detect() is not thread-safe (backends reuse buffers between frames); use one detector per
// thread. It is not meant for the firmware's real-time thread (it allocates).

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::perception {

class Detector {
 public:
  virtual ~Detector() = default;
  Detector() = default;
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  virtual Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) = 0;
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
};

// Greedy per-label non-maximum suppression: within each label keep the highest-logit box and
// drop later boxes whose IoU with a kept box exceeds iou_threshold. Order is preserved.
std::vector<Detection> nms_per_label(std::vector<Detection> detections, double iou_threshold);

// Sort by logit, highest first (stable, so equal logits keep their order).
void sort_by_logit(std::vector<Detection>& detections);

}  // namespace grasp::perception
