#pragma once
// GroundingDINO detector on libtorch (TorchScript). Lives in the separate target grasp_gdino
// so the rest of the host builds without Torch; this header has no Torch types.
//
// The model file is a TorchScript export (tools/export_groundingdino.py) whose forward is
//   forward(img, img_mask, input_ids, attention_mask, position_ids, token_type_ids, text_token_mask)
//     img             [1,3,H,W] float32, RGB, ImageNet mean/std: the frame resized as upstream
//                     (short side 800, long side <= 1333, aspect kept) at the top-left of the
//                     fixed H x W canvas (input_height x input_width), zeros elsewhere
//     img_mask        [1,H,W] bool, true on the canvas's padding (upstream's NestedTensor mask);
//                     see gdino_image.hpp
//     input_ids       [1,L] int64     attention_mask  [1,L] bool
//     position_ids    [1,L] int64     token_type_ids  [1,L] int64 (zeros)
//     text_token_mask [1,L,L] bool    (see gdino_text.hpp for how they are built)
//   -> (logits [1,900,256], boxes [1,900,4])  (a tuple, or a dict with pred_logits/pred_boxes)
// An export with a batch dimension takes B frames at once (every input's first dimension B,
// outputs [B,900,256] and [B,900,4]); max_batch > 1 uses it (detect_batch), with every caption
// padded to the fixed text_length.
//
// Lifecycle: create() (loads vocab + model, checks the forward schema and, unless disabled,
// runs one dry forward to check the output shapes, and one of max_batch frames when batching)
// -> detect() / detect_batch() per frame(s) -> destroy.

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "grasp/perception/detector.hpp"
#include "grasp/perception/gdino_image.hpp"
#include "grasp/perception/gdino_text.hpp"

namespace grasp::perception {

struct GdinoConfig {
  std::filesystem::path model;              // TorchScript file
  std::filesystem::path vocab;              // bert-base-uncased vocab.txt
  std::string device = "cpu";               // "cpu" or "cuda" (or "cuda:N")
  int input_width = 1333;                   // canvas W: the export's fixed img width (holds any landscape frame)
  int input_height = 800;                   // canvas H
  int resize_short_side = kGdinoShortSide;  // upstream's RandomResize([800], max_size=1333)
  int resize_max_side = kGdinoMaxSide;
  std::size_t text_length = 0;  // 0: L = caption tokens; else pad to this fixed L
  PostprocessOptions post;      // thresholds 0.35 / 0.25, NMS off
  bool dry_run_on_load = true;  // one forward at create() to check output shapes
  std::size_t max_batch = 1;    // frames per forward in detect_batch(); > 1 needs text_length > 0
};

inline constexpr std::size_t kGdinoMaxBatch = 64;

// Parses the "gdino" object of the host config; errors name the key and the allowed range.
// Keys: model, vocab (strings, required), device, input_width, input_height, resize_short_side,
// resize_max_side, text_length, box_threshold, text_threshold, nms_iou, max_detections,
// dry_run_on_load, max_batch.
Result<GdinoConfig> gdino_config_from_json(const nlohmann::json& j);

class GdinoDetector final : public Detector {
 public:
  static Result<std::unique_ptr<GdinoDetector>> create(const GdinoConfig& config);
  ~GdinoDetector() override;

  Result<std::vector<Detection>> detect(const image::RgbImage& image, std::span<const std::string> queries) override;
  [[nodiscard]] std::string_view name() const noexcept override { return "gdino"; }
  // One forward per max_batch frames (each with its own queries); results equal detect()'s.
  std::vector<Result<std::vector<Detection>>> detect_batch(
      std::span<const image::RgbImage* const> images, std::span<const std::span<const std::string>> queries) override;
  [[nodiscard]] std::size_t max_batch() const noexcept override;

  // Timing of the last detect() (of a detect_batch(): its sums), for benchmarks and the host's
  // per-frame timings.
  struct Timings {
    double preprocess_us = 0, forward_us = 0, postprocess_us = 0;
  };
  [[nodiscard]] const Timings& last_timings() const noexcept { return timings_; }

 private:
  struct Impl;
  explicit GdinoDetector(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  Timings timings_;
};

}  // namespace grasp::perception
