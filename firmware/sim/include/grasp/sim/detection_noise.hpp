#pragma once
// Detector error injection: makes a perfect (ground-truth) detector err the way
// GroundingDINO does, or adds extra error on top of any detector. It operates on
// grasp::Detection lists, so it wraps whatever produced them.
//
// Per frame, in this order:
//   1. miss:        each detection is dropped with probability miss_rate (p_miss grows
//                   for small boxes: x (1 + small_box_miss_gain * max(0, 1 - area/0.01)));
//   2. jitter:      centre moves by N(0, box_jitter * size) per axis, size scales by
//                   exp(N(0, box_jitter)); the box is clipped to [0,1];
//   3. logit noise: logit += N(0, logit_sigma), clamped to [0, 1];
//   4. threshold:   detections below box_threshold are removed (GroundingDINO's 0.35);
//   5. false positives: Poisson(false_positive_rate) extra boxes per frame, label drawn
//                   from the queries, logit in [box_threshold, fp_logit_max], random
//                   position and size (w, h in [0.05, 0.3]).
// Defaults per level are documented in firmware/sim/README.md.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"
#include "grasp/sim/rng.hpp"
#include "grasp/sim/scenario.hpp"

namespace grasp::sim {

struct DetectionNoiseParams {
  double miss_rate = 0.0;            // [0, 1]
  double small_box_miss_gain = 0.0;  // >= 0
  double false_positive_rate = 0.0;  // expected false boxes per frame, [0, 10]
  double fp_logit_max = 0.5;         // [box_threshold, 1]
  double logit_sigma = 0.0;          // >= 0
  double box_jitter = 0.0;           // relative, [0, 1]
  double box_threshold = 0.35;       // [0, 1]

  [[nodiscard]] Status validate() const;
  static DetectionNoiseParams for_level(Level level) noexcept;
  static DetectionNoiseParams none() noexcept { return {}; }
};

class DetectionNoise {
 public:
  DetectionNoise(const DetectionNoiseParams& params, std::uint64_t seed) noexcept;

  // Applies the error model to `detections` in place. `queries` are the labels false
  // positives may carry (empty: none are added).
  void apply(std::vector<Detection>& detections, std::span<const std::string> queries) noexcept;

  [[nodiscard]] const DetectionNoiseParams& params() const noexcept { return p_; }

 private:
  DetectionNoiseParams p_;
  Rng rng_;
};

}  // namespace grasp::sim
