#pragma once
// Pictures for people: the goal state over the shelf (the paper's Fig. 2 style: shelf grid,
// each group's region filled and labelled), and labelled boxes over any image (detections
// in the demo). Pure drawing into cv::Mat; file I/O only in write_png/read_image.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "grasp/proto/goal.hpp"

namespace grasp::render {

// BGR colour of the i-th group (a fixed, distinguishable palette that repeats after 8).
cv::Scalar group_colour(std::size_t index);
inline constexpr std::size_t kPaletteSize = 8;

struct GoalPictureOptions {
  int width = 960;  // canvas size without a background; ignored with one
  int height = 720;
  const cv::Mat* background = nullptr;  // BGR or grey shelf photo to draw over (borrowed)
  double fill_alpha = 0.35;             // region fill opacity in [0,1]
  bool draw_grid = true;                // shelf bands and column lines
  bool draw_labels = true;              // group query above each region
  cv::Scalar canvas_colour{245, 245, 245};
};

// Errors: kInvalidArgument for a canvas size outside [16, 8192] or an empty background.
Result<cv::Mat> render_goal(const GoalState& goal, const GoalPictureOptions& options = {});

struct LabeledBox {
  Box box;  // normalized [cx, cy, w, h]
  std::string label;
  cv::Scalar colour{0, 200, 0};
  double score = -1.0;  // appended to the label as "0.87" when >= 0
};

// Draws outlines and labels in place; boxes are clipped to the image.
void draw_boxes(cv::Mat& image, std::span<const LabeledBox> boxes, int thickness = 2);

Result<std::vector<std::uint8_t>> encode_png(const cv::Mat& image);
Status write_png(const cv::Mat& image, const std::string& path);
// Any format imgcodecs reads; kNotFound / kBadJson-free errors name the path.
Result<cv::Mat> read_image(const std::string& path);

}  // namespace grasp::render
