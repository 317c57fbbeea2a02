#include "grasp/render/render.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <opencv2/imgproc.hpp>
#if GRASP_RENDER_IMGCODECS
#include <opencv2/imgcodecs.hpp>
#else
#include "grasp/image/file.hpp"
#include "grasp/render/mat_codec.hpp"
#endif

namespace grasp::render {
namespace {

constexpr int kMinSide = 16;
constexpr int kMaxSide = 8192;
const cv::Scalar kGridColour{90, 90, 90};
const cv::Scalar kColumnColour{170, 170, 170};
const cv::Scalar kTextColour{255, 255, 255};

cv::Rect to_rect(const Box& b, const cv::Size& size) {
  const int x0 = static_cast<int>(std::lround(std::clamp(b.x_min(), 0.0, 1.0) * size.width));
  const int x1 = static_cast<int>(std::lround(std::clamp(b.x_max(), 0.0, 1.0) * size.width));
  const int y0 = static_cast<int>(std::lround(std::clamp(b.y_min(), 0.0, 1.0) * size.height));
  const int y1 = static_cast<int>(std::lround(std::clamp(b.y_max(), 0.0, 1.0) * size.height));
  return cv::Rect(cv::Point(x0, y0), cv::Point(x1, y1)) & cv::Rect(0, 0, size.width, size.height);
}

void label(cv::Mat& img, const std::string& text, cv::Point at, const cv::Scalar& bg, double scale) {
  int baseline = 0;
  const int thickness = scale > 0.8 ? 2 : 1;
  const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
  at.x = std::clamp(at.x, 0, std::max(0, img.cols - ts.width - 4));
  at.y = std::clamp(at.y, ts.height + 4, std::max(ts.height + 4, img.rows - baseline));
  const cv::Rect box(at.x, at.y - ts.height - 4, ts.width + 4, ts.height + baseline + 4);
  cv::rectangle(img, box & cv::Rect(0, 0, img.cols, img.rows), bg, cv::FILLED);
  cv::putText(img, text, cv::Point(at.x + 2, at.y - 2), cv::FONT_HERSHEY_SIMPLEX, scale, kTextColour, thickness,
              cv::LINE_AA);
}

double text_scale(const cv::Size& s) { return std::clamp(s.height / 1200.0, 0.4, 1.2); }

void draw_grid(cv::Mat& img, const WorkspaceLayout& l) {
  const cv::Size s = img.size();
  const int x0 = static_cast<int>(std::lround(l.x_min * s.width));
  const int x1 = static_cast<int>(std::lround(l.x_max * s.width)) - 1;
  for (const auto& sh : l.shelves) {
    const int y0 = static_cast<int>(std::lround(sh.y_min * s.height));
    const int y1 = static_cast<int>(std::lround(sh.y_max * s.height)) - 1;
    cv::rectangle(img, cv::Point(x0, y0), cv::Point(x1, y1), kGridColour, 2);
    // The shelf name sits in the margin strip under the target boxes, so it stays readable.
    int baseline = 0;
    const double scale = text_scale(s) * 0.75;
    const cv::Size ts = cv::getTextSize(sh.name, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
    cv::putText(img, sh.name, cv::Point(x1 - ts.width - 6, y1 - 3), cv::FONT_HERSHEY_SIMPLEX, scale, kGridColour, 1,
                cv::LINE_AA);
  }
  if (l.shelves.empty()) return;
  const int top = static_cast<int>(std::lround(l.shelves.front().y_min * s.height));
  const int bottom = static_cast<int>(std::lround(l.shelves.back().y_max * s.height)) - 1;
  // Column boundaries: the central column left/right exclude (paper), or the halfway line.
  const double width = l.x_max - l.x_min;
  const double mid = (l.x_min + l.x_max) / 2.0;
  std::vector<double> xs;
  if (l.exact_halves || l.centre_fraction <= 0.0)
    xs = {mid};
  else
    xs = {mid - width * l.centre_fraction / 2.0, mid + width * l.centre_fraction / 2.0};
  for (double x : xs) {
    const int px = static_cast<int>(std::lround(x * s.width));
    for (int y = top; y < bottom; y += 12)
      cv::line(img, cv::Point(px, y), cv::Point(px, std::min(y + 6, bottom)), kColumnColour, 1);
  }
}

}  // namespace

cv::Scalar group_colour(std::size_t index) {
  static const cv::Scalar kPalette[kPaletteSize] = {
      {200, 80, 30},    // blue
      {40, 40, 210},    // red
      {50, 160, 50},    // green
      {20, 160, 230},   // orange
      {160, 50, 150},   // purple
      {170, 160, 20},   // teal
      {90, 90, 160},    // brown
      {120, 120, 120},  // grey
  };
  return kPalette[index % kPaletteSize];
}

Result<cv::Mat> render_goal(const GoalState& goal, const GoalPictureOptions& o) {
  cv::Mat img;
  if (o.background) {
    if (o.background->empty()) return make_error(ErrorCode::kInvalidArgument, "background: empty image");
    if (o.background->channels() == 1)
      cv::cvtColor(*o.background, img, cv::COLOR_GRAY2BGR);
    else if (o.background->channels() == 4)
      cv::cvtColor(*o.background, img, cv::COLOR_BGRA2BGR);
    else
      img = o.background->clone();
    if (img.depth() != CV_8U) img.convertTo(img, CV_8U);
  } else {
    if (o.width < kMinSide || o.width > kMaxSide || o.height < kMinSide || o.height > kMaxSide) {
      return make_error(ErrorCode::kInvalidArgument, "picture size: width and height must be in [16,8192], got " +
                                                         std::to_string(o.width) + "x" + std::to_string(o.height));
    }
    img = cv::Mat(o.height, o.width, CV_8UC3, o.canvas_colour);
  }
  const double alpha = std::clamp(o.fill_alpha, 0.0, 1.0);
  if (o.draw_grid) draw_grid(img, goal.workspace);
  // Fill first, then outlines and labels on top, so a later group does not hide a label.
  for (std::size_t i = 0; i < goal.groups.size(); ++i) {
    const cv::Scalar colour = group_colour(i);
    for (const auto& b : goal.groups[i].region.boxes) {
      const cv::Rect r = to_rect(b, img.size());
      if (r.empty()) continue;
      cv::Mat roi = img(r);
      cv::Mat fill(roi.size(), roi.type(), colour);
      cv::addWeighted(fill, alpha, roi, 1.0 - alpha, 0.0, roi);
    }
  }
  const double scale = text_scale(img.size());
  std::vector<cv::Rect> label_anchors;
  for (std::size_t i = 0; i < goal.groups.size(); ++i) {
    const cv::Scalar colour = group_colour(i);
    const auto& g = goal.groups[i];
    for (const auto& b : g.region.boxes) {
      const cv::Rect r = to_rect(b, img.size());
      if (!r.empty()) cv::rectangle(img, r, colour, 2);
    }
    if (!o.draw_labels || g.region.boxes.empty()) continue;
    const cv::Rect first = to_rect(g.region.boxes.front(), img.size());
    // Groups sharing a region stack their labels instead of overprinting them.
    const auto stacked = std::count(label_anchors.begin(), label_anchors.end(), first);
    label_anchors.push_back(first);
    const int line_h = static_cast<int>(std::lround(30 * scale / 0.6));
    std::string text = g.query;
    for (std::size_t k = 0; k < g.exclude.size(); ++k) text += (k ? ", " : " except ") + g.exclude[k];
    if (text.size() > 48) text = text.substr(0, 45) + "...";
    label(img, text, cv::Point(first.x + 4, first.y + line_h * static_cast<int>(stacked + 1)), colour, scale);
  }
  return img;
}

void draw_boxes(cv::Mat& image, std::span<const LabeledBox> boxes, int thickness) {
  if (image.empty()) return;
  const double scale = text_scale(image.size());
  for (const auto& lb : boxes) {
    const cv::Rect r = to_rect(lb.box, image.size());
    if (r.empty()) continue;
    cv::rectangle(image, r, lb.colour, thickness);
    std::string text = lb.label;
    if (lb.score >= 0.0) {
      char buf[16];
      std::snprintf(buf, sizeof buf, " %.2f", lb.score);
      text += buf;
    }
    if (!text.empty()) label(image, text, cv::Point(r.x, r.y), lb.colour, scale);
  }
}

Result<std::vector<std::uint8_t>> encode_png(const cv::Mat& image) {
  if (image.empty()) return make_error(ErrorCode::kInvalidArgument, "encode_png: empty image");
#if !GRASP_RENDER_IMGCODECS
  return codec::encode_png(image);
#else
  std::vector<std::uint8_t> out;
  try {
    if (!cv::imencode(".png", image, out))
      return make_error(ErrorCode::kInternal, "encode_png: OpenCV could not encode");
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kInternal, std::string("encode_png: ") + e.what());
  }
  return out;
#endif
}

Status write_png(const cv::Mat& image, const std::string& path) {
  auto bytes = encode_png(image);
  if (!bytes.ok()) return bytes.error();
  std::ofstream out(path, std::ios::binary);
  if (!out) return make_error(ErrorCode::kIo, path + ": cannot open for writing");
  out.write(reinterpret_cast<const char*>(bytes->data()), static_cast<std::streamsize>(bytes->size()));
  if (!out) return make_error(ErrorCode::kIo, path + ": write failed");
  return {};
}

Result<cv::Mat> read_image(const std::string& path) {
#if !GRASP_RENDER_IMGCODECS
  // Bounded before reading: the largest image the codec accepts, generously compressed.
  auto bytes = image::read_file(path, codec::file_limits().max_bytes);
  if (!bytes) return bytes.error();
  return codec::decode_bgr(*bytes, path);
#else
  std::ifstream probe(path, std::ios::binary);
  if (!probe) return make_error(ErrorCode::kNotFound, path + ": cannot open");
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return make_error(ErrorCode::kIo, path + ": " + e.what());
  }
  if (img.empty()) return make_error(ErrorCode::kIo, path + ": not an image OpenCV can read");
  return img;
#endif
}

}  // namespace grasp::render
