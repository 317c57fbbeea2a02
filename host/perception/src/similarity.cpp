#include "grasp/perception/similarity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grasp::perception {
namespace {

struct Corners {
  double x0, y0, x1, y1;
};

Corners to_corners(const Box& b) { return {b.x_min(), b.y_min(), b.x_max(), b.y_max()}; }

Box from_corners(const Corners& c) { return Box{(c.x0 + c.x1) / 2, (c.y0 + c.y1) / 2, c.x1 - c.x0, c.y1 - c.y0}; }

// Step 1 of the paper: if any corner coordinate exceeds 1, divide all x (y) by the global
// maximum x (y) over every box.
void rescale_if_pixels(std::vector<LabeledBox>& goal, std::vector<LabeledBox>& dets) {
  double max_x = 0.0;
  double max_y = 0.0;
  bool over_one = false;
  auto scan = [&](const std::vector<LabeledBox>& v) {
    for (const auto& lb : v) {
      const Corners c = to_corners(lb.box);
      max_x = std::max({max_x, c.x0, c.x1});
      max_y = std::max({max_y, c.y0, c.y1});
      if (c.x0 > 1 || c.x1 > 1 || c.y0 > 1 || c.y1 > 1) over_one = true;
    }
  };
  scan(goal);
  scan(dets);
  if (!over_one) return;
  const double sx = max_x > 0 ? max_x : 1.0;
  const double sy = max_y > 0 ? max_y : 1.0;
  auto apply = [&](std::vector<LabeledBox>& v) {
    for (auto& lb : v) {
      Corners c = to_corners(lb.box);
      c.x0 /= sx;
      c.x1 /= sx;
      c.y0 /= sy;
      c.y1 /= sy;
      lb.box = from_corners(c);
    }
  };
  apply(goal);
  apply(dets);
}

}  // namespace

double iou(const Box& a, const Box& b) noexcept {
  const double ix = std::max(0.0, std::min(a.x_max(), b.x_max()) - std::max(a.x_min(), b.x_min()));
  const double iy = std::max(0.0, std::min(a.y_max(), b.y_max()) - std::max(a.y_min(), b.y_min()));
  const double inter = ix * iy;
  const double uni = std::max(0.0, a.w) * std::max(0.0, a.h) + std::max(0.0, b.w) * std::max(0.0, b.h) - inter;
  return uni > 0 ? inter / uni : 0.0;
}

double centre_distance(const Box& a, const Box& b) noexcept { return std::hypot(a.cx - b.cx, a.cy - b.cy); }

double raw_similarity(const Box& a, const Box& b) noexcept { return iou(a, b) + (1.0 - centre_distance(a, b)); }

SimilarityResult goal_similarity(std::span<const LabeledBox> goal_in, std::span<const LabeledBox> dets_in,
                                 const SimilarityConfig& config) {
  SimilarityResult out;
  if (goal_in.empty()) return out;  // G = 0 -> S = 0
  std::vector<LabeledBox> goal(goal_in.begin(), goal_in.end());
  std::vector<LabeledBox> dets(dets_in.begin(), dets_in.end());
  rescale_if_pixels(goal, dets);

  constexpr double kNone = -std::numeric_limits<double>::infinity();
  out.raw_best.assign(goal.size(), kNone);
  double max_matched = kNone;
  for (std::size_t i = 0; i < goal.size(); ++i) {
    for (const auto& d : dets) {
      if (d.label != goal[i].label) continue;
      const double r = raw_similarity(goal[i].box, d.box);
      out.raw_best[i] = std::max(out.raw_best[i], r);
      max_matched = std::max(max_matched, r);
    }
  }
  out.per_goal.assign(goal.size(), 0.0);
  double sum = 0.0;
  for (std::size_t i = 0; i < goal.size(); ++i) {
    if (out.raw_best[i] == kNone) continue;
    double s = 0.0;
    if (config.normalization == Normalization::kDivideByTwo) {
      s = out.raw_best[i] / 2.0;
    } else if (max_matched > 0) {
      s = out.raw_best[i] / max_matched;
    }
    if (s < config.tau) s = 0.0;
    s = std::clamp(s, 0.0, 1.0);
    out.per_goal[i] = s;
    sum += s;
  }
  out.score = sum / static_cast<double>(goal.size());
  return out;
}

SimilarityResult goal_similarity(std::span<const LabeledBox> goal, std::span<const Detection> detections,
                                 const SimilarityConfig& config) {
  std::vector<LabeledBox> dets;
  dets.reserve(detections.size());
  for (const auto& d : detections) dets.push_back({d.label, d.box});
  return goal_similarity(goal, std::span<const LabeledBox>(dets), config);
}

std::vector<LabeledBox> goal_boxes(const GoalState& goal) {
  std::vector<LabeledBox> out;
  for (const auto& g : goal.groups) {
    for (const auto& b : g.region.boxes) out.push_back({g.query, b});
  }
  return out;
}

PlacementReport check_placement(const GoalState& goal, std::span<const Detection> detections) {
  PlacementReport rep;
  for (std::size_t gi = 0; gi < goal.groups.size(); ++gi) {
    const auto& g = goal.groups[gi];
    bool seen = false;
    for (std::size_t di = 0; di < detections.size(); ++di) {
      const auto& d = detections[di];
      if (d.label != g.query) continue;
      seen = true;
      ++rep.checked;
      if (!g.region.bounds.contains(d.box.cx, d.box.cy)) rep.violations.push_back({gi, di});
    }
    if (!seen) rep.groups_without_detections.push_back(gi);
  }
  rep.all_placed = rep.violations.empty();
  return rep;
}

}  // namespace grasp::perception
