#pragma once
// The host side of an in-process episode: what grasp-host does to a frame, minus the socket.
//   sim frame -> [JPEG encode + decode, optional] -> detector -> error injection -> detections
//
// Detector backends (per query):
//   embedded  host/perception's EmbeddedDetector on the rendered pixels (the real code);
//   oracle    the renderer's ground-truth boxes of the objects the query refers to
//             (ground_truth.hpp), standing in for GroundingDINO on queries the colour
//             detector cannot ground;
//   hybrid    embedded where it can ground the query, oracle otherwise (the default):
//               embedded  colour words, and grey/silver/metal ("metal things": grey that is
//                         not the frame's background tone, see embedded_detector.hpp)
//               oracle    no colour or material word: "bubble wrap", "letter T"
//             (perception::parse_query(q).groundable decides; uses_oracle() reports it).
// Either way the sim's DetectionNoise (miss rate, false positives, logit noise, box jitter,
// per level) is applied afterwards, so errors resemble GroundingDINO's.
//
// Not thread-safe (the detector and decoder reuse buffers): one per episode.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "grasp/image/jpeg.hpp"
#include "grasp/perception/embedded_detector.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/sim/detection_noise.hpp"
#include "grasp/sim/render.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {

enum class DetectorMode : std::uint8_t { kEmbedded, kOracle, kHybrid };
std::string_view to_string(DetectorMode m) noexcept;
bool parse_detector_mode(std::string_view text, DetectorMode& out) noexcept;

struct SceneDetectorConfig {
  DetectorMode mode = DetectorMode::kHybrid;
  bool jpeg_roundtrip = false;  // encode + decode each frame, as over the link
  int jpeg_quality = 80;
  bool noise = true;                          // apply DetectionNoise
  sim::DetectionNoiseParams noise_params;     // usually DetectionNoiseParams::for_level(level)
  double oracle_min_visible_fraction = 0.15;  // less visible than this: GroundingDINO misses it
  std::uint32_t oracle_min_pixels = 40;
  // GroundingDINO-like look-alike confusion, for the queries the oracle answers: a visible look-alike of
  // what a query means (sim::similar_objects, e.g. the orange tape for "yellow tape") is also
  // reported under that query, with a logit lowered by this much. This is what the paper's
  // selection ablation is about; the sim's DetectionNoise draws only random false positives.
  bool lookalike_confusion = true;
  double lookalike_logit_drop = 0.2;
};

struct SceneDetection {
  // Native order, not sorted: the embedded detector's boxes (per query, scan order), then the
  // oracle's (by pre-noise logit, as GroundingDINO's decoder queries come by encoder score), then
  // the error injection's false positives. Labels are queries.
  std::vector<Detection> detections;
  double host_ms = 0.0;    // measured wall time: JPEG round trip + detector + noise
  double detect_ms = 0.0;  // measured wall time of the detector call alone
  std::size_t jpeg_bytes = 0;
};

class SceneDetector {
 public:
  static Result<std::unique_ptr<SceneDetector>> create(const SceneDetectorConfig& cfg, std::uint64_t seed);

  // `gt` is the renderer's ground truth for `frame`; `world` resolves object ids to specs.
  Result<SceneDetection> detect(const image::RgbImage& frame, std::span<const sim::GroundTruthBox> gt,
                                const sim::World& world, std::span<const std::string> queries);

  // Which backend a query goes to under the configured mode.
  [[nodiscard]] bool uses_oracle(const std::string& query) const;
  [[nodiscard]] const SceneDetectorConfig& config() const noexcept { return cfg_; }

 private:
  SceneDetector(const SceneDetectorConfig& cfg, std::uint64_t seed);

  SceneDetectorConfig cfg_;
  sim::DetectionNoise noise_;
  std::unique_ptr<perception::EmbeddedDetector> embedded_;
  std::unique_ptr<image::JpegEncoder> encoder_;  // with jpeg_roundtrip: reused across frames
  std::unique_ptr<image::JpegDecoder> decoder_;
  image::RgbImage rgb_;  // the decoded frame
  std::vector<std::string> embedded_queries_;
  std::vector<std::string> oracle_queries_;
  std::map<std::string, std::vector<std::string>> lookalikes_;  // per query, bounded by distinct queries

  const std::vector<std::string>& lookalikes_of(const std::string& query);
};

}  // namespace grasp::experiments
