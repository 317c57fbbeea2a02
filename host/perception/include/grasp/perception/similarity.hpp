#pragma once
// Goal similarity (paper, Method B.2) and the per-object placement check (extension).
// Pure functions: values in, values out.
//
// Each annotation is (label, b) with b = [cx, cy, w, h].
//   1. Boxes go to corner form. If any coordinate of any box (goal or detection) exceeds 1,
//      every x is divided by the global maximum x and every y by the global maximum y (over
//      all corners of all boxes passed in), as the paper says ("all boxes are scaled to [0,1]
//      by dividing x and y coordinates by their global maxima"). Goal and detections must
//      therefore be in the same coordinate frame.
//   2. r(A, B) = IoU(A, B) + (1 - d(A, B)), d = Euclidean distance between the centres.
//      r lies in [1 - sqrt(2), 2].
//   3. For goal box i, r_i = max r(goal_i, det_j) over detections j with the same label
//      (r_i does not exist when no detection has that label: s_i = 0).
//      Normalization -- the paper says "we normalize by the maximum raw score across
//      label-matched pairs", which reads two ways:
//        (a) kDivideByTwo (default): divide by the largest ATTAINABLE raw score, 2
//            (IoU = 1 and d = 0). s_i = r_i / 2 is then an absolute quality in [.., 1] and
//            S can reach 1 only when every goal box is matched exactly, which is what a
//            termination threshold tau_S needs.
//        (b) kMaxOverMatchedPairs: divide by the largest raw score actually OBSERVED over all
//            label-matched (goal, detection) pairs, M = max_{i,j: label equal} r(goal_i, det_j).
//            The best-matched goal box then always scores 1, so S is relative, not absolute;
//            it is kept for comparison with the paper's wording. When M <= 0 every s_i = 0.
//        (A per-goal reading, r_i / max_j r(goal_i, det_j), is always 1 and so is not offered.)
//   4. s_i = 0 when s_i < tau. S = (1/G) sum s_i over the G goal boxes; S = 0 when G = 0.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "grasp/proto/goal.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::perception {

struct LabeledBox {
  std::string label;
  Box box;
};

enum class Normalization { kDivideByTwo, kMaxOverMatchedPairs };

struct SimilarityConfig {
  // tau: the paper gives no value; 0.5 means "e.g. centres coincide, or IoU 0.5 with the
  // centres 0.5 apart". Must be in [0, 1].
  double tau = 0.5;
  Normalization normalization = Normalization::kDivideByTwo;
};

struct SimilarityResult {
  double score = 0.0;            // S in [0, 1]
  std::vector<double> per_goal;  // s_i after normalization and threshold, one per goal box
  std::vector<double> raw_best;  // r_i before normalization (-inf when no label match)
};

// Intersection over union of two centre-format boxes (0 when the union is empty).
double iou(const Box& a, const Box& b) noexcept;
// Euclidean distance between the centres.
double centre_distance(const Box& a, const Box& b) noexcept;
// r(A, B) = IoU + (1 - d).
double raw_similarity(const Box& a, const Box& b) noexcept;

SimilarityResult goal_similarity(std::span<const LabeledBox> goal, std::span<const LabeledBox> detections,
                                 const SimilarityConfig& config = {});
// Convenience: detections as the detector returns them.
SimilarityResult goal_similarity(std::span<const LabeledBox> goal, std::span<const Detection> detections,
                                 const SimilarityConfig& config = {});

// The goal boxes of a goal state: one (group.query, box) per region box of each group.
std::vector<LabeledBox> goal_boxes(const GoalState& goal);

// Extension: the per-object placement check. Every detection whose label is a group's query
// must have its centre inside that group's region bounds phi. Detections whose label is no
// group's query are ignored (the detector only returns query labels anyway).
struct PlacementViolation {
  std::size_t group_index = 0;
  std::size_t detection_index = 0;  // index into the detections passed in
};
struct PlacementReport {
  bool all_placed = true;   // no violations (vacuously true with no detections)
  std::size_t checked = 0;  // detections that belonged to some group
  std::vector<PlacementViolation> violations;
  std::vector<std::size_t> groups_without_detections;  // the caller decides what absence means
};
PlacementReport check_placement(const GoalState& goal, std::span<const Detection> detections);

}  // namespace grasp::perception
