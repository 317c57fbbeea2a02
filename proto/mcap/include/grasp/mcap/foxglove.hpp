#pragma once
// What a GRASP recording holds, shared by the host's recorder and replay and the firmware's MCAP
// replay camera: the topics, their JSON schemas, and the two Foxglove message types used so that
// Foxglove opens the files and shows the images with their boxes.
//
// Topics (message encoding "json" throughout; log_time = when the host received or sent it,
// publish_time = when the robot captured the frame):
//   /effector/image, /shelf/image              foxglove.CompressedImage (format "jpeg")
//   /effector/annotations, /shelf/annotations  foxglove.ImageAnnotations (boxes + labels, pixels)
//   /effector/detections, /shelf/detections    grasp.Detections: the wire message (proto/PROTOCOL.md)
//   /telemetry                                 grasp.Telemetry: the wire message
//   /task                                      grasp.Task: the wire message (task id + goal state)
//   /session                                   grasp.Session: {"event": "up"|"down", "robot", "reason"}
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::mcap {

struct SchemaDef {
  std::string_view name;
  std::string_view json_schema;
};
extern const SchemaDef kCompressedImageSchema;
extern const SchemaDef kImageAnnotationsSchema;
extern const SchemaDef kDetectionsSchema;
extern const SchemaDef kTelemetrySchema;
extern const SchemaDef kTaskSchema;
extern const SchemaDef kSessionSchema;

inline constexpr std::string_view kTelemetryTopic = "/telemetry";
inline constexpr std::string_view kTaskTopic = "/task";
inline constexpr std::string_view kSessionTopic = "/session";
std::string image_topic(CameraId camera);        // "/effector/image"
std::string annotations_topic(CameraId camera);  // "/effector/annotations"
std::string detections_topic(CameraId camera);   // "/effector/detections"

std::string base64_encode(std::span<const std::uint8_t> bytes);
Result<std::vector<std::uint8_t>> base64_decode(std::string_view text);  // kInvalidArgument on bad input

struct CompressedImage {
  std::uint64_t timestamp_ns = 0;
  std::string frame_id;  // the camera: "effector" | "shelf"
  std::string format;    // "jpeg"
  std::vector<std::uint8_t> data;
};
std::string compressed_image_json(std::uint64_t timestamp_ns, std::string_view frame_id,
                                  std::span<const std::uint8_t> jpeg);
Result<CompressedImage> parse_compressed_image(std::span<const std::uint8_t> json);

// Each detection as a box outline (LINE_LOOP) and a "label logit" text, in pixels of a
// width x height image (boxes are normalized [cx, cy, w, h]).
std::string image_annotations_json(std::uint64_t timestamp_ns, std::span<const Detection> detections, int width,
                                   int height);

}  // namespace grasp::mcap
