#include "grasp/experiments/scene_detector.hpp"

#include <algorithm>
#include <chrono>

#include "grasp/experiments/ground_truth.hpp"

namespace grasp::experiments {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string_view to_string(DetectorMode m) noexcept {
  switch (m) {
    case DetectorMode::kEmbedded:
      return "embedded";
    case DetectorMode::kOracle:
      return "oracle";
    case DetectorMode::kHybrid:
      return "hybrid";
  }
  return "?";
}

bool parse_detector_mode(std::string_view text, DetectorMode& out) noexcept {
  if (text == "embedded")
    out = DetectorMode::kEmbedded;
  else if (text == "oracle")
    out = DetectorMode::kOracle;
  else if (text == "hybrid")
    out = DetectorMode::kHybrid;
  else
    return false;
  return true;
}

SceneDetector::SceneDetector(const SceneDetectorConfig& cfg, std::uint64_t seed)
    : cfg_(cfg), noise_(cfg.noise ? cfg.noise_params : sim::DetectionNoiseParams::none(), seed ^ 0x4E4F495345ULL) {}

Result<std::unique_ptr<SceneDetector>> SceneDetector::create(const SceneDetectorConfig& cfg, std::uint64_t seed) {
  if (cfg.noise) {
    if (auto s = cfg.noise_params.validate(); !s) return s.error();
  }
  if (cfg.jpeg_quality < 1 || cfg.jpeg_quality > 100) {
    return make_error(ErrorCode::kInvalidArgument, "jpeg_quality: must be in [1, 100]");
  }
  std::unique_ptr<SceneDetector> d(new SceneDetector(cfg, seed));
  perception::EmbeddedDetectorConfig ec;
  // Ungroundable queries go to the oracle in hybrid mode; in embedded mode the warning is the
  // detector's honest answer and is counted by the caller, not logged once per episode.
  ec.on_warning = [](std::string_view) {};
  auto emb = perception::EmbeddedDetector::create(ec);
  if (!emb) return emb.error();
  d->embedded_ = std::move(*emb);
  if (cfg.jpeg_roundtrip) {
    auto enc = image::JpegEncoder::create(cfg.jpeg_quality);
    if (!enc) return enc.error();
    d->encoder_ = std::move(*enc);
    auto dec = image::JpegDecoder::create();
    if (!dec) return dec.error();
    d->decoder_ = std::make_unique<image::JpegDecoder>(std::move(*dec));
  }
  return d;
}

const std::vector<std::string>& SceneDetector::lookalikes_of(const std::string& query) {
  auto it = lookalikes_.find(query);
  if (it != lookalikes_.end()) return it->second;
  std::vector<std::string> out;
  for (const auto& o : sim::catalogue()) {
    if (!object_matches(o, query)) continue;
    for (const auto& a : sim::similar_objects(o.name)) {
      const auto& spec = sim::catalogue()[*sim::find_object(a)];
      if (!object_matches(spec, query) && std::find(out.begin(), out.end(), spec.name) == out.end()) {
        out.push_back(spec.name);
      }
    }
  }
  return lookalikes_.emplace(query, std::move(out)).first->second;
}

bool SceneDetector::uses_oracle(const std::string& query) const {
  switch (cfg_.mode) {
    case DetectorMode::kEmbedded:
      return false;
    case DetectorMode::kOracle:
      return true;
    // Colour and grey/metal queries are the embedded detector's; "bubble wrap", "letter T" the oracle's.
    case DetectorMode::kHybrid:
      return !perception::parse_query(query).groundable;
  }
  return false;
}

Result<SceneDetection> SceneDetector::detect(const image::RgbImage& frame, std::span<const sim::GroundTruthBox> gt,
                                             const sim::World& world, std::span<const std::string> queries) {
  SceneDetection out;
  const auto t0 = std::chrono::steady_clock::now();
  embedded_queries_.clear();
  oracle_queries_.clear();
  for (const auto& q : queries) (uses_oracle(q) ? oracle_queries_ : embedded_queries_).push_back(q);

  if (!embedded_queries_.empty()) {
    const image::RgbImage* seen = &frame;
    if (cfg_.jpeg_roundtrip) {
      auto jpg = encoder_->encode(image::ImageView::of(frame));
      if (!jpg) return jpg.error();
      out.jpeg_bytes = jpg->size();
      if (auto s = decoder_->decode(*jpg, rgb_); !s) return s.error();
      seen = &rgb_;
    }
    const auto td = std::chrono::steady_clock::now();
    auto dets = embedded_->detect(*seen, embedded_queries_);
    out.detect_ms = ms_since(td);
    if (!dets) return dets.error();
    out.detections = std::move(*dets);
  }
  const std::size_t oracle_first = out.detections.size();
  if (!oracle_queries_.empty()) {
    const auto objects = world.objects();
    for (const auto& g : gt) {
      if (g.id >= objects.size() || objects[g.id].spec == nullptr) continue;
      if (g.visible_px < cfg_.oracle_min_pixels || g.visible_fraction() < cfg_.oracle_min_visible_fraction) continue;
      for (const auto& q : oracle_queries_) {
        if (!object_matches(*objects[g.id].spec, q)) continue;
        // GroundingDINO is surer of what it sees whole.
        out.detections.push_back({q, g.visible_box, std::clamp(0.40 + 0.45 * g.visible_fraction(), 0.0, 1.0)});
      }
    }
  }
  if (cfg_.lookalike_confusion && cfg_.mode != DetectorMode::kEmbedded) {
    const auto objects = world.objects();
    // Only where the oracle stands in for GroundingDINO: there the target and its look-alikes are
    // modelled alike. Queries the embedded detector grounds keep its own (colour) confusions.
    for (const auto& q : oracle_queries_) {
      const auto& alike = lookalikes_of(q);
      if (alike.empty()) continue;
      for (const auto& g : gt) {
        if (g.id >= objects.size() || objects[g.id].spec == nullptr) continue;
        if (g.visible_px < cfg_.oracle_min_pixels || g.visible_fraction() < cfg_.oracle_min_visible_fraction) continue;
        if (std::find(alike.begin(), alike.end(), objects[g.id].spec->name) == alike.end()) continue;
        const double logit = 0.40 + 0.45 * g.visible_fraction() - cfg_.lookalike_logit_drop;
        out.detections.push_back({q, g.visible_box, std::clamp(logit, 0.0, 1.0)});
      }
    }
  }
  // The oracle's native order. GroundingDINO's decoder queries are the encoder's top proposals in
  // descending encoder score (upstream transformer.py, torch.topk), and predict() keeps them in
  // that order: close to the final logit order, not the same. The oracle's pre-noise logit plays
  // the encoder score; the noise below then moves the final logits (logit_sigma) but not the order.
  std::stable_sort(out.detections.begin() + static_cast<std::ptrdiff_t>(oracle_first), out.detections.end(),
                   [](const Detection& a, const Detection& b) { return a.logit > b.logit; });
  // Not sorted afterwards: the embedded detector's boxes stay in its scan order, and ranking is
  // the selector's job. The noise's false positives come last (DetectionNoise appends them).
  noise_.apply(out.detections, queries);
  out.host_ms = ms_since(t0);
  return out;
}

}  // namespace grasp::experiments
