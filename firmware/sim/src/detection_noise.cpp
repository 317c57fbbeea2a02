#include "grasp/sim/detection_noise.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::sim {

Status DetectionNoiseParams::validate() const {
  auto bad = [](const char* key, const char* range) {
    return make_error(ErrorCode::kInvalidArgument, std::string("detection_noise.") + key + ": must be in " + range);
  };
  if (!(miss_rate >= 0.0 && miss_rate <= 1.0)) return bad("miss_rate", "[0, 1]");
  if (!(small_box_miss_gain >= 0.0 && small_box_miss_gain <= 10.0)) return bad("small_box_miss_gain", "[0, 10]");
  if (!(false_positive_rate >= 0.0 && false_positive_rate <= 10.0)) return bad("false_positive_rate", "[0, 10]");
  if (!(box_threshold >= 0.0 && box_threshold <= 1.0)) return bad("box_threshold", "[0, 1]");
  if (!(fp_logit_max >= box_threshold && fp_logit_max <= 1.0)) return bad("fp_logit_max", "[box_threshold, 1]");
  if (!(logit_sigma >= 0.0 && logit_sigma <= 1.0)) return bad("logit_sigma", "[0, 1]");
  if (!(box_jitter >= 0.0 && box_jitter <= 1.0)) return bad("box_jitter", "[0, 1]");
  return {};
}

DetectionNoiseParams DetectionNoiseParams::for_level(Level level) noexcept {
  DetectionNoiseParams p;
  switch (level) {
    case Level::kEasy:
      p.miss_rate = 0.05;
      p.small_box_miss_gain = 1.0;
      p.false_positive_rate = 0.03;
      p.fp_logit_max = 0.45;
      p.logit_sigma = 0.03;
      p.box_jitter = 0.03;
      break;
    case Level::kMedium:
      p.miss_rate = 0.10;
      p.small_box_miss_gain = 1.5;
      p.false_positive_rate = 0.10;
      p.fp_logit_max = 0.50;
      p.logit_sigma = 0.06;
      p.box_jitter = 0.05;
      break;
    case Level::kHard:
      p.miss_rate = 0.18;
      p.small_box_miss_gain = 2.0;
      p.false_positive_rate = 0.25;
      p.fp_logit_max = 0.55;
      p.logit_sigma = 0.09;
      p.box_jitter = 0.07;
      break;
  }
  return p;
}

DetectionNoise::DetectionNoise(const DetectionNoiseParams& params, std::uint64_t seed) noexcept
    : p_(params), rng_(Rng(seed).fork(0x444554ULL)) {}

void DetectionNoise::apply(std::vector<Detection>& detections, std::span<const std::string> queries) noexcept {
  std::size_t keep = 0;
  for (std::size_t i = 0; i < detections.size(); ++i) {
    Detection d = detections[i];
    const double small = std::max(0.0, 1.0 - d.box.area() / 0.01);
    const double p_miss = std::min(1.0, p_.miss_rate * (1.0 + p_.small_box_miss_gain * small));
    if (rng_.chance(p_miss)) continue;
    if (p_.box_jitter > 0.0) {
      const double w = d.box.w, h = d.box.h;
      double cx = d.box.cx + rng_.normal() * p_.box_jitter * w;
      double cy = d.box.cy + rng_.normal() * p_.box_jitter * h;
      double nw = w * std::exp(rng_.normal() * p_.box_jitter);
      double nh = h * std::exp(rng_.normal() * p_.box_jitter);
      const double x0 = std::clamp(cx - nw / 2, 0.0, 1.0), x1 = std::clamp(cx + nw / 2, 0.0, 1.0);
      const double y0 = std::clamp(cy - nh / 2, 0.0, 1.0), y1 = std::clamp(cy + nh / 2, 0.0, 1.0);
      d.box = Box{0.5 * (x0 + x1), 0.5 * (y0 + y1), x1 - x0, y1 - y0};
      if (d.box.w <= 0.0 || d.box.h <= 0.0) continue;
    }
    if (p_.logit_sigma > 0.0) d.logit = std::clamp(d.logit + rng_.normal() * p_.logit_sigma, 0.0, 1.0);
    if (d.logit < p_.box_threshold) continue;
    detections[keep++] = std::move(d);
  }
  detections.resize(keep);
  if (!queries.empty()) {
    const int n_fp = rng_.poisson(p_.false_positive_rate);
    for (int i = 0; i < n_fp; ++i) {
      Detection d;
      d.label = queries[rng_.below(queries.size())];
      const double w = rng_.uniform(0.05, 0.3), h = rng_.uniform(0.05, 0.3);
      d.box = Box{rng_.uniform(w / 2, 1.0 - w / 2), rng_.uniform(h / 2, 1.0 - h / 2), w, h};
      d.logit = rng_.uniform(p_.box_threshold, p_.fp_logit_max);
      detections.push_back(std::move(d));
    }
  }
}

}  // namespace grasp::sim
