#pragma once
// Scene state: the paper stores each frame as a JSON file of object boxes. One SceneState is
// one frame's detections from one camera:
//   {"frame": 12, "camera": "shelf", "timestamp_us": 1700000000, "width": 640, "height": 480,
//    "detections": [{"label": "blue objects", "box": [cx, cy, w, h], "logit": 0.91}, ...]}
// Boxes are normalized [cx, cy, w, h]. The "detections" array alone is also what
// `grasp-host detect --json` prints: {"detections": [...]}.

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::perception {

struct SceneState {
  std::uint64_t frame = 0;
  CameraId camera = CameraId::kShelf;
  std::int64_t timestamp_us = 0;  // capture time on the sender's clock
  int width = 0;                  // source image size in pixels (0 = unknown)
  int height = 0;
  std::vector<Detection> detections;
};

nlohmann::json detection_to_json(const Detection& d);
nlohmann::json detections_to_json(std::span<const Detection> detections);  // {"detections":[...]}
nlohmann::json scene_state_to_json(const SceneState& state);

// Validates types and ranges; the error names the field ("detections[2].box[1]: ...").
Result<Detection> detection_from_json(const nlohmann::json& j);
Result<SceneState> scene_state_from_json(const nlohmann::json& j);

// Writes the JSON atomically (temp file + rename) so a reader never sees half a frame.
Status write_scene_state(const std::filesystem::path& path, const SceneState& state);

}  // namespace grasp::perception
