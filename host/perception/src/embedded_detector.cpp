#include "grasp/perception/embedded_detector.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <optional>
#include "grey_background.hpp"

namespace grasp::perception {
namespace {

struct HsvRange {
  int h_lo, h_hi, s_lo, s_hi, v_lo, v_hi;  // OpenCV 8-bit HSV: H in [0,180), S and V in [0,255]
};

enum class Kind { kChromatic, kWhite, kBlack, kGrey };

struct Colour {
  std::string_view name;
  Kind kind;
  std::array<HsvRange, 3> ranges;
  int n_ranges;
};

// Hue bands chosen on the simulator's primitives and on photos of everyday coloured objects;
// saturation/value floors keep the grey table, shadows and glare out of the chromatic masks.
// Grey (silver, metal) is the low-saturation, mid-to-bright band; what of it is background is
// decided per frame (see remove_grey_background).
const std::array<Colour, 14> kColours = {{
    {"red", Kind::kChromatic, {{{0, 8, 100, 255, 60, 255}, {170, 179, 100, 255, 60, 255}}}, 2},
    {"orange", Kind::kChromatic, {{{9, 21, 120, 255, 150, 255}}}, 1},
    {"yellow", Kind::kChromatic, {{{22, 35, 90, 255, 100, 255}}}, 1},
    {"green", Kind::kChromatic, {{{36, 85, 70, 255, 40, 255}}}, 1},
    // Lime: the yellow-green end of green, strongly saturated (lime scissors, not an apple).
    {"lime", Kind::kChromatic, {{{33, 44, 150, 255, 90, 255}}}, 1},
    {"cyan", Kind::kChromatic, {{{86, 100, 70, 255, 50, 255}}}, 1},
    {"blue", Kind::kChromatic, {{{101, 130, 80, 255, 40, 255}}}, 1},
    {"purple", Kind::kChromatic, {{{131, 147, 60, 255, 40, 255}}}, 1},
    // Pink: magenta-to-rose hues of moderate saturation, plus light (desaturated, bright) reds
    // such as a pink bottle.
    {"pink", Kind::kChromatic, {{{148, 179, 50, 175, 90, 255}, {0, 8, 35, 99, 150, 255}}}, 2},
    // Magenta: the same hues, strongly saturated (a magenta marker, not a pink highlighter).
    {"magenta", Kind::kChromatic, {{{145, 168, 170, 255, 40, 255}}}, 1},
    // Brown: strongly saturated dark orange. Tan and cardboard (S ~115) are not brown, even on
    // their shaded sides, which fall into the same value band.
    {"brown", Kind::kChromatic, {{{5, 22, 140, 255, 30, 149}}}, 1},
    {"white", Kind::kWhite, {{{0, 179, 0, 40, 200, 255}}}, 1},
    {"black", Kind::kBlack, {{{0, 179, 0, 255, 0, 45}}}, 1},
    {"grey", Kind::kGrey, {{{0, 179, 0, 60, 80, 235}}}, 1},
}};

struct Synonym {
  std::string_view word;
  std::string_view colour;
};
constexpr std::array<Synonym, 31> kColourWords = {{
    {"red", "red"},       {"crimson", "red"},    {"scarlet", "red"},     {"orange", "orange"},   {"yellow", "yellow"},
    {"gold", "yellow"},   {"golden", "yellow"},  {"green", "green"},     {"lime", "lime"},       {"cyan", "cyan"},
    {"teal", "cyan"},     {"turquoise", "cyan"}, {"blue", "blue"},       {"navy", "blue"},       {"purple", "purple"},
    {"violet", "purple"}, {"pink", "pink"},      {"magenta", "magenta"}, {"fuchsia", "magenta"}, {"brown", "brown"},
    {"white", "white"},   {"black", "black"},    {"grey", "grey"},       {"gray", "grey"},       {"silver", "grey"},
    {"metal", "grey"},    {"metallic", "grey"},  {"steel", "grey"},      {"chrome", "grey"},     {"aluminium", "grey"},
    {"aluminum", "grey"},
}};

int colour_index(std::string_view name) {
  for (std::size_t i = 0; i < kColours.size(); ++i)
    if (kColours[i].name == name) return static_cast<int>(i);
  return -1;
}

bool word_in(std::string_view w, std::initializer_list<std::string_view> list) {
  return std::find(list.begin(), list.end(), w) != list.end();
}

// Plural-tolerant: "blocks", "boxes", "bottles".
bool noun_in(std::string_view w, std::initializer_list<std::string_view> list) {
  if (word_in(w, list)) return true;
  if (w.size() > 2 && w.back() == 's' && word_in(w.substr(0, w.size() - 1), list)) return true;
  if (w.size() > 3 && w.ends_with("es") && word_in(w.substr(0, w.size() - 2), list)) return true;
  return false;
}

}  // namespace

QueryPlan parse_query(std::string_view query) {
  QueryPlan plan;
  std::vector<std::string> words;
  std::string cur;
  for (char ch : query) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalpha(c)) {
      cur.push_back(static_cast<char>(std::tolower(c)));
    } else {
      if (!cur.empty()) {
        words.push_back(std::move(cur));
        cur.clear();
      }
      if (ch == '&') words.emplace_back("and");
    }
  }
  if (!cur.empty()) words.push_back(std::move(cur));
  bool said_and = false, said_or = false;
  int prev_colour_word = -2;  // index of the previous colour word, to read "lime green" as one colour
  for (std::size_t wi = 0; wi < words.size(); ++wi) {
    const std::string& w = words[wi];
    for (const auto& s : kColourWords) {
      if (w != s.word) continue;
      const int idx = colour_index(s.colour);
      // "lime green": the first word names the shade of the second; keep only the shade.
      if (prev_colour_word == static_cast<int>(wi) - 1 && words[wi - 1] == "lime") break;
      if (std::find(plan.colours.begin(), plan.colours.end(), idx) == plan.colours.end()) plan.colours.push_back(idx);
      prev_colour_word = static_cast<int>(wi);
      break;
    }
    if (w == "and") said_and = true;
    if (w == "or") said_or = true;
    if (noun_in(w, {"ball", "sphere", "circle", "circular", "disc", "disk", "orb", "round"}))
      plan.shape = QueryPlan::Shape::kRound;
    else if (noun_in(w, {"block", "cube", "box", "square", "brick", "cuboid"}))
      plan.shape = QueryPlan::Shape::kBoxy;
    else if (noun_in(w, {"prism", "rectangular", "rect", "rectangle"}))
      plan.shape = QueryPlan::Shape::kPrism;
    else if (noun_in(w, {"bottle", "cylinder", "can", "cup", "mug", "jar", "tin"}))
      plan.shape = QueryPlan::Shape::kCylinder;
    // Not "marker": a calibration marker is a cube (experiments' sim calibration asks for "red marker").
    else if (noun_in(w, {"tube", "stick", "rod", "bar", "tall", "pen", "pencil", "highlighter", "screwdriver"}))
      plan.shape = QueryPlan::Shape::kElongated;
    if (word_in(w, {"small", "little", "tiny", "mini"})) plan.size = QueryPlan::Size::kSmall;
    if (word_in(w, {"large", "big", "huge"})) plan.size = QueryPlan::Size::kLarge;
  }
  // "black and yellow screwdriver" names ONE object with both colours; "red and blue blocks"
  // (plural) or "red or blue" name a union. Irregular plurals count as singular here.
  const std::string& last = words.empty() ? std::string() : words.back();
  const bool plural =
      last.size() > 2 && last.back() == 's' && !word_in(last, {"scissors", "pliers", "glasses", "tongs"});
  plan.all_colours = plan.colours.size() > 1 && said_and && !said_or && !plural;
  plan.groundable = !plan.colours.empty();
  if (!plan.groundable) {
    plan.reason =
        "no colour or material word the embedded detector can ground (red, orange, yellow, green, lime, "
        "cyan, blue, purple, pink, magenta, brown, white, black, grey/silver/metal); configure a "
        "GroundingDINO model for this query";
  }
  return plan;
}

namespace {

// What kinds of colour a query's mask holds: they decide the colour-strength measure and
// whether the grey filters apply.
struct MaskKinds {
  bool chromatic = false;
  bool grey = false;
  Kind achromatic = Kind::kWhite;
};

// The detector's per-frame buffers, reused frame after frame (no heap growth once warm).
struct FrameBuffers {
  cv::Mat small, hsv, morph_kernel, mask, tmp, labels, stats, centroids;
  cv::Mat tone;  // CV_16U tone bin per grey pixel (valid where the grey mask is set)
  std::array<cv::Mat, kColours.size()> colour_masks;
  std::array<bool, kColours.size()> have_mask{};
  detail::ToneHistogram tone_hist{};
  detail::ToneMask tone_background{};
  std::vector<double> sum_s, sum_v;
  std::vector<std::uint32_t> colour_px;  // per component x plan colour, for "X and Y" queries
  std::vector<cv::Point> points, hull, poly;
  MaskKinds kinds;  // of the current query's mask
};

}  // namespace

struct EmbeddedDetector::Work : FrameBuffers {};

EmbeddedDetector::EmbeddedDetector(EmbeddedDetectorConfig config)
    : config_(std::move(config)), work_(std::make_unique<Work>()) {
  work_->morph_kernel = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
}
EmbeddedDetector::~EmbeddedDetector() = default;

Result<std::unique_ptr<EmbeddedDetector>> EmbeddedDetector::create(EmbeddedDetectorConfig config) {
  if (config.work_width < 16 || config.work_width > 4096)
    return make_error(ErrorCode::kInvalidArgument, "embedded.work_width: must be in [16, 4096]");
  if (!(config.min_area_fraction >= 0 && config.min_area_fraction < config.max_area_fraction &&
        config.max_area_fraction <= 1))
    return make_error(ErrorCode::kInvalidArgument,
                      "embedded.min_area_fraction/max_area_fraction: need 0 <= min < max <= 1");
  if (!(config.min_logit >= 0 && config.min_logit <= 1))
    return make_error(ErrorCode::kInvalidArgument, "embedded.min_logit: must be in [0,1]");
  if (!(config.grey_background_bin_fraction > 0 && config.grey_background_bin_fraction <= 1))
    return make_error(ErrorCode::kInvalidArgument, "embedded.grey_background_bin_fraction: must be in (0,1]");
  if (!config.on_warning) config.on_warning = [](std::string_view msg) { spdlog::warn("{}", msg); };
  if (!config.on_note) config.on_note = [](std::string_view msg) { spdlog::info("{}", msg); };
  if (!config.on_repeat_note) config.on_repeat_note = [](std::string_view msg) { spdlog::debug("{}", msg); };
  if (!config.note_once) {
    static const std::shared_ptr<NoteOnce> process_wide = std::make_shared<NoteOnce>();
    config.note_once = process_wide;
  }
  return std::unique_ptr<EmbeddedDetector>(new EmbeddedDetector(std::move(config)));
}

const QueryPlan& EmbeddedDetector::plan_for(const std::string& query) {
  auto it = plans_.find(query);
  if (it != plans_.end()) return it->second;
  constexpr std::size_t kMaxPlans = 4096;  // bounded memory even if queries change every frame
  if (plans_.size() >= kMaxPlans) plans_.clear();
  QueryPlan plan = parse_query(query);
  if (!plan.groundable) config_.on_warning("embedded detector: query \"" + query + "\": " + plan.reason);
  return plans_.emplace(query, std::move(plan)).first->second;
}

namespace {

// One connected component of the query's mask, in work-image pixels.
struct Blob {
  int label = 0;
  int bx = 0, by = 0, bw = 0, bh = 0, area = 0;
  double frac = 0.0;  // area / frame
  bool cut = false;   // touches a frame edge: a partial silhouette
};

// The outline measures the shape words are judged on.
struct BlobShape {
  double box_fill = 0.0;  // area / axis-aligned box
  double fill = 0.0;      // area / rotated rectangle (the box fill when not measured)
  double aspect = 1.0;
  int corners = 0;
};

Blob blob_at(const FrameBuffers& w, int l, double frame_px) {
  Blob b;
  b.label = l;
  b.bx = w.stats.at<int>(l, cv::CC_STAT_LEFT);
  b.by = w.stats.at<int>(l, cv::CC_STAT_TOP);
  b.bw = w.stats.at<int>(l, cv::CC_STAT_WIDTH);
  b.bh = w.stats.at<int>(l, cv::CC_STAT_HEIGHT);
  b.area = w.stats.at<int>(l, cv::CC_STAT_AREA);
  b.frac = b.area / frame_px;
  b.cut = b.bx == 0 || b.by == 0 || b.bx + b.bw == w.labels.cols || b.by + b.bh == w.labels.rows;
  return b;
}

// "black and yellow screwdriver": every named colour must be a real part of the blob -- unless
// the blob is cut by the frame edge, where the missing part may be out of view (the claw above
// the yellow half of the handle): then it is a weaker match. nullopt: not this object.
std::optional<double> conjunction_gain(const FrameBuffers& w, std::size_t nc, const Blob& b) {
  if (nc == 0) return 1.0;
  bool all = true;
  for (std::size_t k = 0; k < nc; ++k)
    all = all && w.colour_px[static_cast<std::size_t>(b.label) * nc + k] >= std::max(4.0, 0.08 * b.area);
  if (!all && !b.cut) return std::nullopt;
  return all ? 1.0 : 0.7;
}

// Grey seen in a frame corner (touching two perpendicular edges) is what lies past the table's
// edge -- floor, wall -- not an object on it.
bool in_frame_corner(const FrameBuffers& w, const Blob& b) {
  const bool left = b.bx == 0, right = b.bx + b.bw == w.labels.cols;
  const bool top = b.by == 0, bottom = b.by + b.bh == w.labels.rows;
  return (left || right) && (top || bottom);
}

// Shape words are judged on the blob's minimum-area rotated rectangle, so a block turned 30
// degrees is still a block and a tilted bottle still elongated. Without `rotated` only the
// axis-aligned box is measured (cheap; enough when no shape word applies).
BlobShape measure_shape(FrameBuffers& w, const Blob& b, bool rotated) {
  BlobShape s;
  s.box_fill = static_cast<double>(b.area) / (static_cast<double>(b.bw) * b.bh);
  s.fill = s.box_fill;
  s.aspect = static_cast<double>(std::max(b.bw, b.bh)) / std::max(1, std::min(b.bw, b.bh));
  if (!rotated) return s;
  w.points.clear();
  for (int y = b.by; y < b.by + b.bh; ++y) {
    const int* lab = w.labels.ptr<int>(y);
    for (int x = b.bx; x < b.bx + b.bw; ++x)
      if (lab[x] == b.label) w.points.emplace_back(x, y);
  }
  const cv::RotatedRect rr = cv::minAreaRect(w.points);
  const double rw = std::max(1.0, static_cast<double>(rr.size.width) + 1.0);  // pixel extents
  const double rh = std::max(1.0, static_cast<double>(rr.size.height) + 1.0);
  s.fill = std::min(1.0, b.area / (rw * rh));
  s.aspect = std::max(rw, rh) / std::min(rw, rh);
  // Corners tell a box (4-6 after perspective) from a ball (a smooth outline).
  cv::convexHull(w.points, w.hull);
  cv::approxPolyDP(w.hull, w.poly, 0.04 * cv::arcLength(w.hull, true), true);
  s.corners = static_cast<int>(w.poly.size());
  return s;
}

// How well a whole (uncut) blob matches the query's shape word; nullopt: it does not.
std::optional<double> whole_shape_gain(QueryPlan::Shape shape, const BlobShape& s) {
  switch (shape) {
    case QueryPlan::Shape::kRound:
      if (s.aspect > 1.45 || s.fill < 0.55 || s.fill > 0.95 || s.corners <= 6) return std::nullopt;
      return 1.0;
    case QueryPlan::Shape::kBoxy: {
      // fill >= 0.6 admits a cube's hexagonal silhouette in perspective and a block partly
      // hidden behind another object; longer than ~2:1 reads as a prism, bottle or bar.
      if (s.fill < 0.6 || s.aspect > 2.2 || s.corners > 7) return std::nullopt;
      // Longer than a cube in perspective (a prism seen from above) is a weaker block, and so
      // is a smooth, full, squat outline (a cylinder's disc seen from above).
      double gain = 1.0 - 0.3 * std::clamp((s.aspect - 1.6) / 0.6, 0.0, 1.0);
      if (s.corners >= 7 && s.fill >= 0.7 && s.aspect <= 1.35) gain *= 0.7;
      return gain;
    }
    case QueryPlan::Shape::kPrism:
      // A rectangular prism is a box longer than it is wide (9 x 3.5 cm: 2.6:1 from above); seen
      // along its axis it is squarer, so only clearly non-box outlines are rejected.
      if (s.fill < 0.55 || s.corners > 8 || s.aspect > 6.0) return std::nullopt;
      // The squarer, the weaker the match (end-on, mostly hidden, or a cube): 0.55 at 1.1:1,
      // full from 2:1.
      return 0.55 + 0.45 * std::clamp((s.aspect - 1.1) / 0.9, 0.0, 1.0);
    case QueryPlan::Shape::kCylinder:
      // A bottle, can or cup is elongated from the side, a disc from above, and from close above
      // a crescent around its own cap: only a long thin outline (a marker, a highlighter lying
      // down) is inconsistent with it.
      if (s.aspect > 4.0) return std::nullopt;
      return 1.0;
    case QueryPlan::Shape::kElongated:
      if (s.aspect < 1.4) return std::nullopt;
      return 1.0;
    case QueryPlan::Shape::kAny:
      return 1.0;
  }
  return 1.0;
}

// The shape factor of a blob's logit; nullopt: rejected. A blob cut by the frame edge (the
// object is near, or half out of view) shows a partial silhouette: its shape says nothing about
// the object, so shape words do not reject it; it ranks a little lower than a whole match.
std::optional<double> shape_gain(const QueryPlan& plan, const MaskKinds& kinds, const Blob& b, const BlobShape& s) {
  double gain = 1.0;
  if (b.cut && plan.shape != QueryPlan::Shape::kAny) gain = 0.9;
  // What is left of grey structure after the background guard (board edges, panel faces in
  // shade) is strips and frames; a metal thing, even a thin wrench at an angle, fills most of
  // its rotated rectangle.
  if (kinds.grey && (s.fill < 0.45 || s.aspect > 7.0)) return std::nullopt;
  if (kinds.grey && b.cut) gain = 0.9;
  if (!b.cut) {
    const auto whole = whole_shape_gain(plan.shape, s);
    if (!whole) return std::nullopt;
    // Only the box and prism words grade a whole match; the others accept it as it is.
    if (plan.shape == QueryPlan::Shape::kBoxy || plan.shape == QueryPlan::Shape::kPrism) gain = *whole;
  }
  return gain;
}

bool size_matches(const QueryPlan& plan, const EmbeddedDetectorConfig& config, double frac) {
  if (plan.size == QueryPlan::Size::kSmall && frac > config.small_max_fraction) return false;
  if (plan.size == QueryPlan::Size::kLarge && frac < config.large_min_fraction) return false;
  return true;
}

// Saturation relative to what a clearly coloured object shows (pink and brown are desaturated
// by nature): a full-strength match at S >= 0.45; value for white and black; greyness for grey.
double colour_strength(const MaskKinds& kinds, double mean_s, double mean_v) {
  if (kinds.chromatic) return std::min(1.0, mean_s / 0.45);
  if (kinds.achromatic == Kind::kWhite) return mean_v;
  if (kinds.achromatic == Kind::kBlack) return 1.0 - mean_v;
  return 0.4 + 0.6 * std::clamp(1.0 - mean_s / (60.0 / 255.0), 0.0, 1.0);  // the greyer the surer
}

// Per component: the sums of saturation and value and, for "X and Y" queries, the pixels of each
// named colour.
void sum_components(FrameBuffers& w, const QueryPlan& plan, std::size_t n, std::size_t nc) {
  w.sum_s.assign(n, 0.0);
  w.sum_v.assign(n, 0.0);
  w.colour_px.assign(n * nc, 0U);
  for (int y = 0; y < w.labels.rows; ++y) {
    const int* lab = w.labels.ptr<int>(y);
    const std::uint8_t* px = w.hsv.ptr<std::uint8_t>(y);
    for (int x = 0; x < w.labels.cols; ++x) {
      const int l = lab[x];
      if (l == 0) continue;
      w.sum_s[static_cast<std::size_t>(l)] += px[3 * x + 1];
      w.sum_v[static_cast<std::size_t>(l)] += px[3 * x + 2];
      for (std::size_t k = 0; k < nc; ++k)
        if (w.colour_masks[static_cast<std::size_t>(plan.colours[k])].ptr<std::uint8_t>(y)[x] != 0)
          ++w.colour_px[static_cast<std::size_t>(l) * nc + k];
    }
  }
}

// The detection a component makes for the query, if any. Confidence = (0.2 + 0.45 fill + 0.35
// colour strength) x shape gain x colour gain, clamped to [0,1].
std::optional<Detection> blob_detection(FrameBuffers& w, const std::string& query, const QueryPlan& plan,
                                        const MaskKinds& kinds, const EmbeddedDetectorConfig& config, int l) {
  const double frame_px = static_cast<double>(w.small.rows) * w.small.cols;
  const Blob b = blob_at(w, l, frame_px);
  if (b.frac < config.min_area_fraction || b.frac > config.max_area_fraction) return std::nullopt;
  const std::size_t nc = plan.all_colours ? plan.colours.size() : 0;
  const auto colour_gain = conjunction_gain(w, nc, b);
  if (!colour_gain) return std::nullopt;
  if (kinds.grey && in_frame_corner(w, b)) return std::nullopt;
  const BlobShape s = measure_shape(w, b, (plan.shape != QueryPlan::Shape::kAny && !b.cut) || kinds.grey);
  const auto gain = shape_gain(plan, kinds, b, s);
  if (!gain) return std::nullopt;
  if (!size_matches(plan, config, b.frac)) return std::nullopt;
  const double mean_s = w.sum_s[static_cast<std::size_t>(l)] / b.area / 255.0;
  const double mean_v = w.sum_v[static_cast<std::size_t>(l)] / b.area / 255.0;
  const double strength = colour_strength(kinds, mean_s, mean_v);
  const double logit =
      std::clamp((0.2 + 0.45 * std::max(s.box_fill, s.fill) + 0.35 * strength) * *gain * *colour_gain, 0.0, 1.0);
  if (logit < config.min_logit) return std::nullopt;
  Detection d;
  d.label = query;
  const double cols = w.labels.cols, rows = w.labels.rows;
  d.box = Box{(b.bx + b.bw / 2.0) / cols, (b.by + b.bh / 2.0) / rows, b.bw / cols, b.bh / rows};
  d.logit = logit;
  return d;
}

// The colour's own mask over the work image, from its HSV ranges.
void colour_mask(const FrameBuffers& w, const Colour& col, cv::Mat& m, cv::Mat& tmp) {
  for (int r = 0; r < col.n_ranges; ++r) {
    const HsvRange& h = col.ranges[static_cast<std::size_t>(r)];
    cv::inRange(w.hsv, cv::Scalar(h.h_lo, h.s_lo, h.v_lo), cv::Scalar(h.h_hi, h.s_hi, h.v_hi), r == 0 ? m : tmp);
    if (r > 0) cv::bitwise_or(m, tmp, m);
  }
}

}  // namespace

void EmbeddedDetector::prepare_frame(const image::RgbImage& image) {
  Work& w = *work_;
  const int iw = static_cast<int>(image.width), ih = static_cast<int>(image.height);
  const int ww = std::min(config_.work_width, iw);
  const int wh = std::max(1, static_cast<int>(std::lround(static_cast<double>(ih) * ww / iw)));
  const cv::Mat src(ih, iw, CV_8UC3, const_cast<std::uint8_t*>(image.pixels.data()));
  if (ww == iw) {
    src.copyTo(w.small);
  } else {
    cv::resize(src, w.small, {ww, wh}, 0, 0, cv::INTER_AREA);
  }
  cv::cvtColor(w.small, w.hsv, cv::COLOR_RGB2HSV);
}

void EmbeddedDetector::note_grey_background(double removed) {
  if (removed <= 0.0 || grey_background_noted_) return;
  grey_background_noted_ = true;
  const std::string note = "embedded detector: grey/metal queries: the frame's dominant grey tones (" +
                           std::to_string(static_cast<int>(std::lround(100.0 * removed))) +
                           "% of it: table, shelf boards, wall) are background and are not reported as objects";
  if (config_.note_once->first())
    config_.on_note(note);
  else
    config_.on_repeat_note(note);
}

// The union of the plan's colour masks (each built once per frame, grey minus its background),
// opened and closed 3x3 into work_->mask, and what kinds of colour it holds into work_->kinds.
void EmbeddedDetector::query_mask(const QueryPlan& plan) {
  Work& w = *work_;
  MaskKinds& kinds = w.kinds;
  kinds = MaskKinds{};
  for (std::size_t k = 0; k < plan.colours.size(); ++k) {
    const auto ci = static_cast<std::size_t>(plan.colours[k]);
    const Colour& col = kColours[ci];
    if (!w.have_mask[ci]) {
      cv::Mat& m = w.colour_masks[ci];
      colour_mask(w, col, m, w.tmp);
      if (col.kind == Kind::kGrey)
        note_grey_background(detail::remove_grey_background(w.small, w.hsv, m, w.tone, w.tone_hist, w.tone_background,
                                                            config_.grey_background_bin_fraction));
      w.have_mask[ci] = true;
    }
    if (k == 0)
      w.colour_masks[ci].copyTo(w.mask);
    else
      cv::bitwise_or(w.mask, w.colour_masks[ci], w.mask);
    if (col.kind == Kind::kChromatic)
      kinds.chromatic = true;
    else
      kinds.achromatic = col.kind;
    if (col.kind == Kind::kGrey) kinds.grey = true;
  }
  cv::morphologyEx(w.mask, w.tmp, cv::MORPH_OPEN, w.morph_kernel);
  cv::morphologyEx(w.tmp, w.mask, cv::MORPH_CLOSE, w.morph_kernel);
}

void EmbeddedDetector::detect_query(const std::string& query, const QueryPlan& plan, std::vector<Detection>& out) {
  Work& w = *work_;
  query_mask(plan);
  const int n = cv::connectedComponentsWithStats(w.mask, w.labels, w.stats, w.centroids, 8, CV_32S);
  if (n <= 1) return;
  sum_components(w, plan, static_cast<std::size_t>(n), plan.all_colours ? plan.colours.size() : 0);
  // Components are numbered in scan order (top to bottom, left to right): that is the order the
  // detections keep.
  std::vector<Detection> found;
  for (int l = 1; l < n; ++l) {
    if (auto d = blob_detection(w, query, plan, w.kinds, config_, l)) found.push_back(std::move(*d));
  }
  keep_highest(found, config_.max_per_query);
  for (auto& d : found) out.push_back(std::move(d));
}

Result<std::vector<Detection>> EmbeddedDetector::detect(const image::RgbImage& image,
                                                        std::span<const std::string> queries) {
  if (!image.valid())
    return make_error(ErrorCode::kInvalidArgument,
                      "embedded detector: image " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                          " with " + std::to_string(image.pixels.size()) + " bytes is not valid RGB8");
  std::vector<Detection> out;
  bool prepared = false;
  work_->have_mask.fill(false);
  for (std::size_t qi = 0; qi < queries.size(); ++qi) {
    const std::string& query = queries[qi];
    const auto before = queries.begin() + static_cast<std::ptrdiff_t>(qi);
    if (std::find(queries.begin(), before, query) != before) continue;  // duplicate: one set per label
    const QueryPlan& plan = plan_for(query);
    if (!plan.groundable) continue;
    if (!prepared) {
      prepare_frame(image);
      prepared = true;
    }
    detect_query(query, plan, out);
  }
  // Native order: per query in the queries' order, within a query in scan order. Not sorted:
  // ranking is the selector's job.
  return out;
}

}  // namespace grasp::perception
