#include "grasp/perception/embedded_detector.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace grasp::perception {
namespace {

struct HsvRange {
  int h_lo, h_hi, s_lo, s_hi, v_lo, v_hi;  // OpenCV 8-bit HSV: H in [0,180), S and V in [0,255]
};

enum class Kind { kChromatic, kWhite, kBlack };

struct Colour {
  std::string_view name;
  Kind kind;
  std::array<HsvRange, 3> ranges;
  int n_ranges;
};

// Hue bands chosen on the simulator's primitives and on photos of everyday coloured objects;
// saturation/value floors keep the grey table, shadows and glare out of the chromatic masks.
const std::array<Colour, 11> kColours = {{
    {"red", Kind::kChromatic, {{{0, 8, 100, 255, 60, 255}, {170, 179, 100, 255, 60, 255}}}, 2},
    {"orange", Kind::kChromatic, {{{9, 21, 120, 255, 150, 255}}}, 1},
    {"yellow", Kind::kChromatic, {{{22, 35, 90, 255, 100, 255}}}, 1},
    {"green", Kind::kChromatic, {{{36, 85, 70, 255, 40, 255}}}, 1},
    {"cyan", Kind::kChromatic, {{{86, 100, 70, 255, 50, 255}}}, 1},
    {"blue", Kind::kChromatic, {{{101, 130, 80, 255, 40, 255}}}, 1},
    {"purple", Kind::kChromatic, {{{131, 147, 60, 255, 40, 255}}}, 1},
    // Pink: magenta hues, plus light (desaturated, bright) reds such as a pink bottle.
    {"pink", Kind::kChromatic, {{{148, 169, 50, 255, 90, 255}, {0, 8, 35, 99, 150, 255}, {170, 179, 35, 99, 150, 255}}}, 3},
    {"brown", Kind::kChromatic, {{{5, 22, 80, 255, 30, 149}}}, 1},
    {"white", Kind::kWhite, {{{0, 179, 0, 40, 200, 255}}}, 1},
    {"black", Kind::kBlack, {{{0, 179, 0, 255, 0, 45}}}, 1},
}};

struct Synonym {
  std::string_view word;
  std::string_view colour;
};
constexpr std::array<Synonym, 19> kColourWords = {{
    {"red", "red"},       {"crimson", "red"},    {"scarlet", "red"},   {"orange", "orange"},
    {"yellow", "yellow"}, {"gold", "yellow"},    {"golden", "yellow"}, {"green", "green"},
    {"cyan", "cyan"},     {"teal", "cyan"},      {"turquoise", "cyan"}, {"blue", "blue"},
    {"navy", "blue"},     {"purple", "purple"},  {"violet", "purple"}, {"pink", "pink"},
    {"magenta", "pink"},  {"brown", "brown"},    {"white", "white"},
}};

constexpr std::array<std::string_view, 7> kUngroundable = {"grey", "gray", "silver", "metal", "metallic", "steel",
                                                           "chrome"};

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
    } else if (!cur.empty()) {
      words.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (!cur.empty()) words.push_back(std::move(cur));
  bool asked_grey = false;
  for (const auto& w : words) {
    for (const auto& s : kColourWords) {
      if (w == s.word) {
        const int idx = colour_index(s.colour);
        if (std::find(plan.colours.begin(), plan.colours.end(), idx) == plan.colours.end()) plan.colours.push_back(idx);
      }
    }
    if (w == "black") {
      const int idx = colour_index("black");
      if (std::find(plan.colours.begin(), plan.colours.end(), idx) == plan.colours.end()) plan.colours.push_back(idx);
    }
    if (std::find(kUngroundable.begin(), kUngroundable.end(), w) != kUngroundable.end()) asked_grey = true;
    if (noun_in(w, {"ball", "sphere", "circle", "circular", "disc", "disk", "orb", "round"}))
      plan.shape = QueryPlan::Shape::kRound;
    else if (noun_in(w, {"block", "cube", "box", "square", "rectangular", "brick", "prism", "cuboid"}))
      plan.shape = QueryPlan::Shape::kBoxy;
    else if (noun_in(w, {"bottle", "cylinder", "can", "tube", "stick", "rod", "bar", "tall"}))
      plan.shape = QueryPlan::Shape::kElongated;
    if (word_in(w, {"small", "little", "tiny", "mini"})) plan.size = QueryPlan::Size::kSmall;
    if (word_in(w, {"large", "big", "huge"})) plan.size = QueryPlan::Size::kLarge;
  }
  plan.groundable = !plan.colours.empty();
  if (!plan.groundable) {
    plan.reason = asked_grey ? "grey/silver/metal objects are not grounded by the embedded colour detector (they look "
                               "like the neutral table); configure a GroundingDINO model for this query"
                             : "no colour word the embedded detector can ground (red, orange, yellow, green, cyan, "
                               "blue, purple, pink, brown, white, black); configure a GroundingDINO model for this query";
  }
  return plan;
}

struct EmbeddedDetector::Work {
  cv::Mat small, hsv, morph_kernel, mask, tmp, labels, stats, centroids;
  std::array<cv::Mat, kColours.size()> colour_masks;
  std::array<bool, kColours.size()> have_mask{};
  std::vector<double> sum_s, sum_v;
  std::vector<cv::Point> points, hull, poly;
};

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
  if (!config.on_warning) config.on_warning = [](std::string_view msg) { spdlog::warn("{}", msg); };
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

Result<std::vector<Detection>> EmbeddedDetector::detect(const RgbImage& image, std::span<const std::string> queries) {
  if (!image.valid())
    return make_error(ErrorCode::kInvalidArgument, "embedded detector: image " + std::to_string(image.width) + "x" +
                                                       std::to_string(image.height) + " with " +
                                                       std::to_string(image.pixels.size()) + " bytes is not valid RGB8");
  std::vector<Detection> out;
  Work& w = *work_;
  bool converted = false;
  w.have_mask.fill(false);
  for (std::size_t qi = 0; qi < queries.size(); ++qi) {
    const std::string& query = queries[qi];
    if (std::find(queries.begin(), queries.begin() + static_cast<std::ptrdiff_t>(qi), query) !=
        queries.begin() + static_cast<std::ptrdiff_t>(qi))
      continue;  // duplicate query: one set of detections per label
    const QueryPlan& plan = plan_for(query);
    if (!plan.groundable) continue;
    if (!converted) {
      const int ww = std::min(config_.work_width, image.width);
      const int wh = std::max(1, static_cast<int>(std::lround(static_cast<double>(image.height) * ww / image.width)));
      const cv::Mat src(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.pixels.data()));
      if (ww == image.width) {
        src.copyTo(w.small);
      } else {
        cv::resize(src, w.small, {ww, wh}, 0, 0, cv::INTER_AREA);
      }
      cv::cvtColor(w.small, w.hsv, cv::COLOR_RGB2HSV);
      converted = true;
    }
    bool chromatic = false;
    Kind achromatic = Kind::kWhite;
    for (std::size_t k = 0; k < plan.colours.size(); ++k) {
      const auto ci = static_cast<std::size_t>(plan.colours[k]);
      const Colour& col = kColours[ci];
      if (!w.have_mask[ci]) {
        cv::Mat& m = w.colour_masks[ci];
        for (int r = 0; r < col.n_ranges; ++r) {
          const HsvRange& h = col.ranges[static_cast<std::size_t>(r)];
          cv::inRange(w.hsv, cv::Scalar(h.h_lo, h.s_lo, h.v_lo), cv::Scalar(h.h_hi, h.s_hi, h.v_hi),
                      r == 0 ? m : w.tmp);
          if (r > 0) cv::bitwise_or(m, w.tmp, m);
        }
        w.have_mask[ci] = true;
      }
      if (k == 0) w.colour_masks[ci].copyTo(w.mask);
      else cv::bitwise_or(w.mask, w.colour_masks[ci], w.mask);
      if (col.kind == Kind::kChromatic) chromatic = true;
      else achromatic = col.kind;
    }
    cv::morphologyEx(w.mask, w.tmp, cv::MORPH_OPEN, w.morph_kernel);
    cv::morphologyEx(w.tmp, w.mask, cv::MORPH_CLOSE, w.morph_kernel);
    const int n = cv::connectedComponentsWithStats(w.mask, w.labels, w.stats, w.centroids, 8, CV_32S);
    if (n <= 1) continue;
    w.sum_s.assign(static_cast<std::size_t>(n), 0.0);
    w.sum_v.assign(static_cast<std::size_t>(n), 0.0);
    for (int y = 0; y < w.labels.rows; ++y) {
      const int* lab = w.labels.ptr<int>(y);
      const std::uint8_t* px = w.hsv.ptr<std::uint8_t>(y);
      for (int x = 0; x < w.labels.cols; ++x) {
        const int l = lab[x];
        if (l == 0) continue;
        w.sum_s[static_cast<std::size_t>(l)] += px[3 * x + 1];
        w.sum_v[static_cast<std::size_t>(l)] += px[3 * x + 2];
      }
    }
    const double frame_px = static_cast<double>(w.labels.rows) * w.labels.cols;
    const std::size_t first = out.size();
    for (int l = 1; l < n; ++l) {
      const int bx = w.stats.at<int>(l, cv::CC_STAT_LEFT);
      const int by = w.stats.at<int>(l, cv::CC_STAT_TOP);
      const int bw = w.stats.at<int>(l, cv::CC_STAT_WIDTH);
      const int bh = w.stats.at<int>(l, cv::CC_STAT_HEIGHT);
      const int area = w.stats.at<int>(l, cv::CC_STAT_AREA);
      const double frac = area / frame_px;
      if (frac < config_.min_area_fraction || frac > config_.max_area_fraction) continue;
      const double box_fill = static_cast<double>(area) / (static_cast<double>(bw) * bh);
      double fill = box_fill;
      int corners = 0;
      double aspect = static_cast<double>(std::max(bw, bh)) / std::max(1, std::min(bw, bh));
      if (plan.shape != QueryPlan::Shape::kAny) {
        // Shape words are judged on the blob's minimum-area rotated rectangle, so a block
        // turned 30 degrees is still a block and a tilted bottle still elongated.
        w.points.clear();
        for (int y = by; y < by + bh; ++y) {
          const int* lab = w.labels.ptr<int>(y);
          for (int x = bx; x < bx + bw; ++x)
            if (lab[x] == l) w.points.emplace_back(x, y);
        }
        const cv::RotatedRect rr = cv::minAreaRect(w.points);
        const double rw = std::max(1.0, static_cast<double>(rr.size.width) + 1.0);  // pixel extents
        const double rh = std::max(1.0, static_cast<double>(rr.size.height) + 1.0);
        fill = std::min(1.0, area / (rw * rh));
        aspect = std::max(rw, rh) / std::min(rw, rh);
        // Corners tell a box (4-6 after perspective) from a ball (a smooth outline).
        cv::convexHull(w.points, w.hull);
        cv::approxPolyDP(w.hull, w.poly, 0.04 * cv::arcLength(w.hull, true), true);
        corners = static_cast<int>(w.poly.size());
      }
      switch (plan.shape) {
        case QueryPlan::Shape::kRound:
          if (aspect > 1.35 || fill < 0.6 || fill > 0.92 || corners <= 6) continue;
          break;
        case QueryPlan::Shape::kBoxy:
          // fill >= 0.7 admits a cube's hexagonal silhouette in perspective; longer than
          // 2:1 reads as a bottle or bar.
          if (fill < 0.7 || aspect > 2.0 || corners > 6) continue;
          break;
        case QueryPlan::Shape::kElongated:
          if (aspect < 1.4) continue;
          break;
        case QueryPlan::Shape::kAny: break;
      }
      if (plan.size == QueryPlan::Size::kSmall && frac > config_.small_max_fraction) continue;
      if (plan.size == QueryPlan::Size::kLarge && frac < config_.large_min_fraction) continue;
      const double mean_s = w.sum_s[static_cast<std::size_t>(l)] / area / 255.0;
      const double mean_v = w.sum_v[static_cast<std::size_t>(l)] / area / 255.0;
      const double strength = chromatic ? mean_s : (achromatic == Kind::kWhite ? mean_v : 1.0 - mean_v);
      const double logit = std::clamp(0.2 + 0.45 * std::max(box_fill, fill) + 0.35 * strength, 0.0, 1.0);
      if (logit < config_.min_logit) continue;
      Detection d;
      d.label = query;
      d.box = Box{(bx + bw / 2.0) / w.labels.cols, (by + bh / 2.0) / w.labels.rows,
                  static_cast<double>(bw) / w.labels.cols, static_cast<double>(bh) / w.labels.rows};
      d.logit = logit;
      out.push_back(std::move(d));
    }
    // Keep the best max_per_query of this query.
    std::stable_sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
                     [](const Detection& a, const Detection& b) { return a.logit > b.logit; });
    if (out.size() - first > config_.max_per_query) out.resize(first + config_.max_per_query);
  }
  sort_by_logit(out);
  return out;
}

}  // namespace grasp::perception
