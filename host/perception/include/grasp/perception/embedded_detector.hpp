#pragma once
// The embedded detector: the default when no GroundingDINO model is configured. No weights.
//
// What it grounds (and nothing else -- it is honest about its reach):
//   colour words   red, orange, yellow, green, lime, cyan (teal, turquoise), blue (navy), purple
//                  (violet), pink, magenta (fuchsia), brown, white, black. Several colours in
//                  one query ("red or blue blocks") are a union; "black and yellow screwdriver"
//                  (colours joined by "and"/"&", a singular noun) needs every colour in one blob
//                  (a blob cut by the frame edge may lack one: x0.7). "lime green" is lime.
//   material words grey (gray, silver, metal, metallic, steel, chrome, aluminium): the
//                  low-saturation, mid-to-bright band, minus the frame's background tones
//                  (below). Metal is grounded as "a grey that is not the background".
//   shape words    (fill and aspect of the blob's minimum-area rotated rectangle; corners =
//                  vertices of its convex hull simplified to 4 % of the perimeter)
//                  round (ball, sphere, circle, circular, disc, disk, orb): fill 0.55..0.95,
//                    aspect <= 1.45, more than 6 corners
//                  boxy (block, cube, box, square, brick, cuboid): fill >= 0.6, aspect <= 2.2,
//                    at most 7 corners (a cube in perspective is a hexagon; occlusion adds one);
//                    longer than 1.6:1, or a smooth full squat disc, ranks lower
//                  prism (prism, rectangular, rect): fill >= 0.55, at most 8 corners, aspect
//                    <= 6; the squarer, the lower it ranks (x0.55 at 1.1:1, full from 2:1)
//                  cylinder (bottle, cylinder, can, cup, mug, jar, tin): aspect <= 4 -- from
//                    the side it is elongated, from above a disc, from close above a crescent
//                    around its cap
//                  elongated (tube, stick, rod, bar, tall, pen, pencil, highlighter,
//                    screwdriver): aspect >= 1.4
//                  A blob cut by the frame edge is a partial silhouette: shape words do not
//                  reject it (its logit is x0.9), so a target stays detected as the claw nears it.
//   size words     small (little, tiny, mini), large (big, huge, large)
// A query must contain a colour or material word to be groundable. Other words are accepted as
// category nouns ("yellow tape", "blue objects") that it cannot verify: they neither help nor
// hurt. A query with none -- "bubble wrap", "letter T" -- gets ONE warning (per distinct query,
// not per frame) and no detections.
//
// Grey background guard: a grey table, white shelf boards, a painted wall are large flat areas
// of one tone (value x blue-red chroma), a metal object is a small area of its own. When a grey
// surface is in view (one tone >= 10 % of the frame, or grey >= 40 %), every tone covering more
// than grey_background_bin_fraction of the frame and a tenth of the dominant tone is background,
// with the same paint in other light (see remove_grey_background); grey pixels near those tones
// are dropped before the components are formed (tones, not components: a can standing on a
// board touches it). Grey blobs must then fill 45 % of their rotated rectangle, be at most 7:1
// and not sit in a frame corner. Said once per process (see NoteOnce), at debug level after that.
//
// Method, per frame: downscale to work_width (INTER_AREA, which also averages sensor noise),
// one RGB->HSV conversion shared by all queries, one inRange mask per colour (cached across the
// queries of the frame), a 3x3 open + close, 8-connected components, then filters (minimum
// area, background-sized blobs, shape, size). Confidence is logit-like in [0,1]: it grows with
// the blob's fill ratio (area / box area) and its colour strength (mean saturation relative to
// 0.45, or value for white/black, or greyness), and it drops when a shape word matches only
// weakly or the blob is cut by the frame edge.
//
// Order (detector.hpp): per query in the order given, within a query in scan order (components
// numbered by their first pixel, top to bottom, left to right); max_per_query keeps the highest
// logits of a query without reordering them.

#include <atomic>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "grasp/perception/detector.hpp"

namespace grasp::perception {

// Whether a one-time note was said yet, shared by the detectors that should say it once between
// them. A config without one gets the process's (experiments create a detector per episode, and
// the log said the same note every episode); a test gives its detectors their own, so nothing
// global has to be reset between tests.
class NoteOnce {
 public:
  // True exactly once per object, from any thread.
  bool first() noexcept { return !said_.exchange(true, std::memory_order_relaxed); }

 private:
  std::atomic<bool> said_{false};
};

struct EmbeddedDetectorConfig {
  int work_width = 160;               // internal processing width in pixels (aspect preserved)
  double min_area_fraction = 0.0015;  // smallest blob, as a fraction of the frame
  double max_area_fraction = 0.5;     // larger blobs are background (table, wall), dropped
  double small_max_fraction = 0.02;   // "small": blob area <= this fraction of the frame
  double large_min_fraction = 0.05;   // "large": blob area >= this fraction of the frame
  double min_logit = 0.3;             // detections below are dropped
  std::size_t max_per_query = 16;     // per query, the highest logits are kept
  // Grey tones covering more than this fraction of the frame are background (see above).
  double grey_background_bin_fraction = 0.03;
  // Called once per distinct query the detector cannot ground. Defaults to spdlog::warn.
  std::function<void(std::string_view)> on_warning;
  // The grey background note, when the guard first removes something in this detector: through
  // on_note (default spdlog::info) if it is the first of the detectors sharing note_once, else
  // through on_repeat_note (default spdlog::debug). At most once per detector either way.
  std::function<void(std::string_view)> on_note;
  std::function<void(std::string_view)> on_repeat_note;
  std::shared_ptr<NoteOnce> note_once;  // empty: the process-wide one
};

// The parsed meaning of a query (exposed for tests and for `grasp-host detect --explain`).
struct QueryPlan {
  std::vector<int> colours;  // indices into the colour table
  enum class Shape { kAny, kRound, kBoxy, kPrism, kCylinder, kElongated } shape = Shape::kAny;
  enum class Size { kAny, kSmall, kLarge } size = Size::kAny;
  bool all_colours = false;  // "black and yellow screwdriver": every colour in one blob
  bool groundable = false;
  std::string reason;  // why not, when !groundable
};

QueryPlan parse_query(std::string_view query);

class EmbeddedDetector final : public Detector {
 public:
  static Result<std::unique_ptr<EmbeddedDetector>> create(EmbeddedDetectorConfig config = {});
  ~EmbeddedDetector() override;

  Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) override;
  [[nodiscard]] std::string_view name() const noexcept override { return "embedded"; }

 private:
  explicit EmbeddedDetector(EmbeddedDetectorConfig config);
  const QueryPlan& plan_for(const std::string& query);
  // The steps of detect(): downscale and convert the frame once; per groundable query, its
  // colour mask (query_mask, which says the grey background note at most once), then its
  // components scored into detections (detect_query).
  void prepare_frame(const image::RgbImage& image);
  void note_grey_background(double removed_fraction);
  void query_mask(const QueryPlan& plan);
  void detect_query(const std::string& query, const QueryPlan& plan, std::vector<Detection>& out);

  struct Work;
  EmbeddedDetectorConfig config_;
  std::unordered_map<std::string, QueryPlan> plans_;  // bounded by distinct queries seen
  bool grey_background_noted_ = false;
  std::unique_ptr<Work> work_;
};

}  // namespace grasp::perception
