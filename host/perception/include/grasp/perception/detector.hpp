#pragma once
// The open-vocabulary detector interface.
//
// Contract (the paper relies on it): every returned Detection has
//   - label: exactly one of `queries` (byte-for-byte), never anything else;
//   - box:   [cx, cy, w, h] normalized to the input image, (0,0) top-left;
//   - logit: a confidence in [0, 1].
// Detections come in the backend's NATIVE order, not sorted by logit: GroundingDINO's in the
// order of its decoder queries, as upstream predict() returns them (the boxes above
// box_threshold, unsorted); the embedded detector's per query, in the queries' order, and within
// a query in scan order (connected components numbered top to bottom, left to right). Ranking is
// the selector's job (firmware/control selection.hpp): "highest_logit" ranks, "first" takes the
// first box in this order, as the paper's first-match ablation does.
//
// Lifecycle: create (backend-specific static create()) -> detect() per frame -> destroy.
// detect() is not thread-safe (backends reuse buffers between frames); use one detector per
// thread. It is not meant for the firmware's real-time thread (it allocates).
//
// Batching: detect_batch() answers several frames, each with its own queries, in one call; its
// i-th result equals detect(*images[i], queries[i]). The default loops over detect(); a backend
// that gains from batching (one forward of B frames) overrides it and reports how many frames it
// takes at once in max_batch(). Callers batch only frames of one size (width x height).

#include <cstddef>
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

  // One result per image; images.size() == queries.size() (else every result is an error).
  virtual std::vector<Result<std::vector<Detection>>> detect_batch(
      std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries);
  // Frames detect_batch() gains from taking at once (>= 1).
  [[nodiscard]] virtual std::size_t max_batch() const noexcept { return 1; }
};

// Greedy per-label non-maximum suppression: boxes are visited highest logit first, and a box is
// dropped when its IoU with an already kept box of the same label exceeds iou_threshold. The
// kept boxes keep their input order.
std::vector<Detection> nms_per_label(std::vector<Detection> detections, double iou_threshold);

// Keeps the `n` highest-logit detections (ties: the earlier one) and drops the rest; the kept
// ones keep their input order.
void keep_highest(std::vector<Detection>& detections, std::size_t n);

// Sort by logit, highest first (stable, so equal logits keep their order). For displays and
// tests; detectors do not call it.
void sort_by_logit(std::vector<Detection>& detections);

}  // namespace grasp::perception
