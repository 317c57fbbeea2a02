// Config parsing for the GroundingDINO backend; torch-free so it lives in grasp_perception.
#include <nlohmann/json.hpp>

#include "grasp/perception/gdino.hpp"
#include "grasp/session/json_reader.hpp"

namespace grasp::perception {

Result<GdinoConfig> gdino_config_from_json(const nlohmann::json& j) {
  GdinoConfig c;
  std::string model, vocab;
  session::JsonSection s(
      j, "gdino",
      {"model", "vocab", "device", "input_width", "input_height", "resize_short_side", "resize_max_side", "text_length",
       "box_threshold", "text_threshold", "nms_iou", "max_detections", "dry_run_on_load", "max_batch"});
  s.required("model").string("model", 4096, model, session::Empty::kRejected);
  s.required("vocab").string("vocab", 4096, vocab, session::Empty::kRejected);
  s.string("device", 32, c.device);
  if (s.ok() && c.device != "cpu" && !c.device.starts_with("cuda"))
    s.fail("device", "must be \"cpu\" or \"cuda[:N]\", got \"" + c.device + "\"");
  s.integer("input_width", 32, 4096, c.input_width)
      .integer("input_height", 32, 4096, c.input_height)
      .integer("resize_short_side", 16, 4096, c.resize_short_side)
      .integer("resize_max_side", 16, 8192, c.resize_max_side)
      .integer("text_length", 0, kGdinoMaxTextLen, c.text_length)
      .integer("max_detections", 1, 900, c.post.max_detections)
      .number("box_threshold", 0.0, 1.0, c.post.box_threshold)
      .number("text_threshold", 0.0, 1.0, c.post.text_threshold)
      .number("nms_iou", 0.0, 1.0, c.post.nms_iou)
      .boolean("dry_run_on_load", c.dry_run_on_load)
      .integer("max_batch", 1, kGdinoMaxBatch, c.max_batch);
  if (auto st = s.status(); !st) return st.error();
  c.model = model;
  c.vocab = vocab;
  return c;
}

}  // namespace grasp::perception
