#pragma once
// The pictures of a task report (grasp-host serve --report, grasp-bench demo): an effector frame
// annotated with what the detector said and what the controller chose, the final shelf view
// with the goal regions over it, and a contact sheet of such frames. Pure drawing into cv::Mat.

#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::render {

struct FrameAnnotation {
  std::span<const Detection> detections;  // outlined in their group's colour (by query)
  const GoalState* goal = nullptr;        // maps labels to group colours; may be null
  bool has_target = false;                // the controller's target: a red cross
  Box target{};
  std::string caption;  // drawn in a bar at the top, wrapped to the frame's width
};

// The caption of a report's key frame: "t=12.3s ALIGN (first detection)". t_s is the robot's
// task time (from the frames' capture times), not the host's wall clock.
std::string key_frame_caption(double t_s, const std::string& state, const std::string& why_kept);

// A copy of `bgr` with the annotation drawn, plus a marker at the image centre (where the
// paper's controller drives the target box).
cv::Mat annotate_frame(const cv::Mat& bgr, const FrameAnnotation& annotation);

// The shelf view with the goal regions filled over it, the detections outlined, and `caption`
// in a bar added below it (the picture grows by the bar; the caption is wrapped to its width, so
// it is never cut off). Errors: an empty image.
Result<cv::Mat> shelf_view_with_goal(const cv::Mat& shelf_bgr, const GoalState& goal,
                                     std::span<const Detection> detections, const std::string& caption);

// Tiles resized to tile_w x tile_h, `cols` per row, on a dark background (one blank tile when
// there are none).
cv::Mat contact_sheet(std::span<const cv::Mat> tiles, int cols = 4, int tile_w = 320, int tile_h = 240);

// An RGB image -> a BGR cv::Mat copy.
cv::Mat bgr_from_rgb(const image::RgbImage& rgb);

}  // namespace grasp::render
