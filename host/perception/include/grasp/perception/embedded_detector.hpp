#pragma once
// The embedded detector: the default when no GroundingDINO model is configured. No weights.
//
// What it grounds (and nothing else -- it is honest about its reach):
//   colour words   red, orange, yellow, green, cyan (teal, turquoise), blue (navy), purple
//                  (violet), pink (magenta), brown, white, black. Several colours in one
//                  query ("red or blue blocks") are a union.
//   shape words    (fill = blob area / rectangle area)
//                  (fill and aspect of the blob's minimum-area rotated rectangle; corners =
//                  vertices of its convex hull simplified to 4 % of the perimeter)
//                  round (ball, sphere, circle, circular, disc, disk, orb): fill 0.6..0.92,
//                    aspect <= 1.35, more than 6 corners
//                  boxy (block, cube, box, square, rectangular, brick, prism, cuboid):
//                    fill >= 0.7, aspect <= 2, at most 6 corners (a cube in perspective is a
//                    hexagon)
//                  elongated (bottle, cylinder, can, tube, stick, rod, bar, tall): aspect >= 1.4
//   size words     small (little, tiny, mini), large (big, huge, large)
// A query must contain a colour word to be groundable. Other words are accepted as category
// nouns ("yellow tape", "blue objects") that it cannot verify: they neither help nor hurt.
// A query with no colour word -- "metal things", "bubble wrap", "letter T" -- gets ONE warning
// (per distinct query, not per frame) and no detections. Grey/silver/metal is deliberately
// not grounded: on a neutral (grey) table low saturation is the background, not an object.
//
// Method, per frame: downscale to work_width (INTER_AREA, which also averages sensor noise),
// one RGB->HSV conversion shared by all queries, one inRange mask per colour (cached across the
// queries of the frame), a 3x3 open + close, 8-connected components, then filters (minimum
// area, background-sized blobs, shape, size). Confidence is logit-like in [0,1]: it grows with
// the blob's fill ratio (area / box area) and its mean saturation-and-value strength, and it
// drops when a shape word matches only weakly.

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "grasp/perception/detector.hpp"

namespace grasp::perception {

struct EmbeddedDetectorConfig {
  int work_width = 160;              // internal processing width in pixels (aspect preserved)
  double min_area_fraction = 0.0015; // smallest blob, as a fraction of the frame
  double max_area_fraction = 0.5;    // larger blobs are background (table, wall), dropped
  double small_max_fraction = 0.02;  // "small": blob area <= this fraction of the frame
  double large_min_fraction = 0.05;  // "large": blob area >= this fraction of the frame
  double min_logit = 0.3;            // detections below are dropped
  std::size_t max_per_query = 16;
  // Called once per distinct query the detector cannot ground. Defaults to spdlog::warn.
  std::function<void(std::string_view)> on_warning;
};

// The parsed meaning of a query (exposed for tests and for `grasp-host detect --explain`).
struct QueryPlan {
  std::vector<int> colours;  // indices into the colour table
  enum class Shape { kAny, kRound, kBoxy, kElongated } shape = Shape::kAny;
  enum class Size { kAny, kSmall, kLarge } size = Size::kAny;
  bool groundable = false;
  std::string reason;  // why not, when !groundable
};

QueryPlan parse_query(std::string_view query);

class EmbeddedDetector final : public Detector {
 public:
  static Result<std::unique_ptr<EmbeddedDetector>> create(EmbeddedDetectorConfig config = {});
  ~EmbeddedDetector() override;

  Result<std::vector<Detection>> detect(const RgbImage& image, std::span<const std::string> queries) override;
  [[nodiscard]] std::string_view name() const noexcept override { return "embedded"; }

 private:
  explicit EmbeddedDetector(EmbeddedDetectorConfig config);
  const QueryPlan& plan_for(const std::string& query);

  struct Work;
  EmbeddedDetectorConfig config_;
  std::unordered_map<std::string, QueryPlan> plans_;  // bounded by distinct queries seen
  std::unique_ptr<Work> work_;
};

}  // namespace grasp::perception
