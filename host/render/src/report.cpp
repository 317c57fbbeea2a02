#include "grasp/render/report.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "grasp/render/render.hpp"

namespace grasp::render {
namespace {

std::size_t group_of(const GoalState* goal, const std::string& label) {
  if (goal == nullptr) return 0;
  for (std::size_t g = 0; g < goal->groups.size(); ++g) {
    if (goal->groups[g].query == label) return g;
  }
  return 0;
}

std::vector<LabeledBox> labeled(std::span<const Detection> dets, const GoalState* goal) {
  std::vector<LabeledBox> boxes;
  boxes.reserve(dets.size());
  for (const auto& d : dets) boxes.push_back({d.box, d.label, group_colour(group_of(goal, d.label)), d.logit});
  return boxes;
}

constexpr int kCaptionFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kCaptionScale = 0.6;
constexpr int kCaptionMargin = 8;  // px left and right of the text
constexpr int kCaptionLineH = 24;  // px per line
constexpr int kCaptionPad = 6;     // px above the first and below the last line

int text_width(const std::string& t) {
  int baseline = 0;
  return cv::getTextSize(t, kCaptionFont, kCaptionScale, 1, &baseline).width;
}

// `text` broken at spaces into lines no wider than `width` px (a word wider than that on its own
// is cut by characters).
std::vector<std::string> wrap_caption(const std::string& text, int width) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t sp = text.find(' ', i);
    std::string word = text.substr(i, sp == std::string::npos ? std::string::npos : sp - i);
    i = sp == std::string::npos ? text.size() : sp + 1;
    while (!word.empty()) {
      std::string tried = line;
      if (!tried.empty()) tried += ' ';
      tried += word;
      if (text_width(tried) <= width) {
        line = tried;
        word.clear();
      } else if (!line.empty()) {
        lines.push_back(std::move(line));
        line.clear();
      } else {
        std::size_t n = word.size();
        while (n > 1 && text_width(word.substr(0, n)) > width) --n;
        lines.push_back(word.substr(0, n));
        word.erase(0, n);
      }
    }
  }
  if (!line.empty()) lines.push_back(std::move(line));
  return lines;
}

// The caption in white on a black bar, wrapped to the image's width: over the top of the image,
// or (bottom) in a bar added below it, so a footer never covers the picture nor runs off its edge.
void caption_bar(cv::Mat& img, const std::string& text, bool bottom) {
  if (text.empty() || img.empty()) return;
  const auto lines = wrap_caption(text, std::max(1, img.cols - 2 * kCaptionMargin));
  const int bar_h = 2 * kCaptionPad + kCaptionLineH * static_cast<int>(lines.size());
  int y0 = 0;
  if (bottom) {
    cv::Mat grown(img.rows + bar_h, img.cols, img.type(), cv::Scalar::all(0));
    img.copyTo(grown(cv::Rect(0, 0, img.cols, img.rows)));
    y0 = img.rows;
    img = grown;
  } else {
    cv::rectangle(img, {0, 0}, {img.cols, std::min(img.rows, bar_h)}, cv::Scalar(0, 0, 0), cv::FILLED);
  }
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const int baseline_y = y0 + kCaptionPad + kCaptionLineH * static_cast<int>(k + 1) - 7;
    cv::putText(img, lines[k], {kCaptionMargin, baseline_y}, kCaptionFont, kCaptionScale, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
  }
}

}  // namespace

std::string key_frame_caption(double t_s, const std::string& state, const std::string& why_kept) {
  char caption[192];
  std::snprintf(caption, sizeof caption, "t=%.1fs %s (%s)", t_s, state.c_str(), why_kept.c_str());
  return caption;
}

cv::Mat bgr_from_rgb(const image::RgbImage& rgb) {
  cv::Mat view(static_cast<int>(rgb.height), static_cast<int>(rgb.width), CV_8UC3,
               const_cast<std::uint8_t*>(rgb.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Mat annotate_frame(const cv::Mat& bgr, const FrameAnnotation& a) {
  cv::Mat img = bgr.clone();
  if (img.empty()) return img;
  const auto boxes = labeled(a.detections, a.goal);
  draw_boxes(img, boxes, 2);
  if (a.has_target) {
    const cv::Point c(static_cast<int>(a.target.cx * img.cols), static_cast<int>(a.target.cy * img.rows));
    cv::drawMarker(img, c, cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 24, 3);
  }
  cv::drawMarker(img, {img.cols / 2, img.rows / 2}, cv::Scalar(255, 255, 255), cv::MARKER_TILTED_CROSS, 14, 1);
  caption_bar(img, a.caption, false);
  return img;
}

Result<cv::Mat> shelf_view_with_goal(const cv::Mat& shelf_bgr, const GoalState& goal, std::span<const Detection> dets,
                                     const std::string& caption) {
  if (shelf_bgr.empty()) return make_error(ErrorCode::kInvalidArgument, "shelf view: empty image");
  GoalPictureOptions opt;
  opt.background = &shelf_bgr;
  opt.fill_alpha = 0.25;
  auto pic = render_goal(goal, opt);
  if (!pic) return pic.error();
  cv::Mat out = std::move(*pic);
  const auto boxes = labeled(dets, &goal);
  draw_boxes(out, boxes, 2);
  caption_bar(out, caption, true);
  return out;
}

cv::Mat contact_sheet(std::span<const cv::Mat> tiles, int cols, int tile_w, int tile_h) {
  cols = std::max(1, cols);
  const int n = std::max<int>(1, static_cast<int>(tiles.size()));
  const int rows = (n + cols - 1) / cols;
  cv::Mat sheet(rows * (tile_h + 4) + 4, cols * (tile_w + 4) + 4, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int i = 0; i < static_cast<int>(tiles.size()); ++i) {
    const cv::Mat& src = tiles[static_cast<std::size_t>(i)];
    if (src.empty()) continue;
    cv::Mat t;
    cv::resize(src, t, {tile_w, tile_h}, 0, 0, cv::INTER_AREA);
    if (t.channels() == 1) cv::cvtColor(t, t, cv::COLOR_GRAY2BGR);
    const int x = 4 + (i % cols) * (tile_w + 4);
    const int y = 4 + (i / cols) * (tile_h + 4);
    t.copyTo(sheet(cv::Rect(x, y, tile_w, tile_h)));
  }
  return sheet;
}

}  // namespace grasp::render
