// The recording vocabulary: JSON schemas (JSON Schema draft 7, as Foxglove's own jsonschema
// exports), base64 and the two Foxglove messages.
#include "grasp/mcap/foxglove.hpp"

#include <array>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace grasp::mcap {
using json = nlohmann::json;

namespace {

json time_json(std::uint64_t ns) { return {{"sec", ns / 1'000'000'000ULL}, {"nsec", ns % 1'000'000'000ULL}}; }

constexpr std::string_view kB64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

}  // namespace

// The schemas are kept literal so a reader sees exactly what Foxglove publishes.
const SchemaDef kCompressedImageSchema{
    "foxglove.CompressedImage",
    R"({"title":"foxglove.CompressedImage","description":"A compressed image","type":"object","properties":{)"
    R"("timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},)"
    R"("nsec":{"type":"integer","minimum":0,"maximum":999999999}}},)"
    R"("frame_id":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"},)"
    R"("format":{"type":"string"}}})"};

const SchemaDef kImageAnnotationsSchema{
    "foxglove.ImageAnnotations",
    R"({"title":"foxglove.ImageAnnotations","description":"Array of annotations for a 2D image","type":"object",)"
    R"("properties":{"circles":{"type":"array","items":{"type":"object"}},)"
    R"("points":{"type":"array","items":{"type":"object","title":"foxglove.PointsAnnotation","properties":{)"
    R"("timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},)"
    R"("type":{"type":"integer","description":"0 UNKNOWN, 1 POINTS, 2 LINE_LOOP, 3 LINE_STRIP, 4 LINE_LIST"},)"
    R"("points":{"type":"array","items":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"}}}},)"
    R"("outline_color":{"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},)"
    R"("b":{"type":"number"},"a":{"type":"number"}}},)"
    R"("outline_colors":{"type":"array","items":{"type":"object"}},"fill_color":{"type":"object"},)"
    R"("thickness":{"type":"number"}}}},)"
    R"("texts":{"type":"array","items":{"type":"object","title":"foxglove.TextAnnotation","properties":{)"
    R"("timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},)"
    R"("position":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"}}},)"
    R"("text":{"type":"string"},"font_size":{"type":"number"},"text_color":{"type":"object"},)"
    R"("background_color":{"type":"object"}}}}}})"};

const SchemaDef kDetectionsSchema{
    "grasp.Detections",
    R"({"title":"grasp.Detections","description":"The link's Detections message, see proto/PROTOCOL.md",)"
    R"("type":"object","properties":{"frame_sequence":{"type":"integer"},"camera":{"type":"string"},)"
    R"("detections":{"type":"array","items":{"type":"object","properties":{"label":{"type":"string"},)"
    R"("box":{"type":"array","items":{"type":"number"}},"logit":{"type":"number"}}}},)"
    R"("goal_similarity":{"type":"number"},"timings":{"type":"object"}}})"};

const SchemaDef kTelemetrySchema{
    "grasp.Telemetry",
    R"({"title":"grasp.Telemetry","description":"The link's Telemetry message, see proto/PROTOCOL.md",)"
    R"("type":"object","properties":{"fsm_state":{"type":"string"},"joint_targets":{"type":"array",)"
    R"("items":{"type":"number"}},"loop":{"type":"object"},"placed":{"type":"integer"},"target":{"type":"object"}}})"};

const SchemaDef kTaskSchema{
    "grasp.Task",
    R"({"title":"grasp.Task","description":"The link's Task message: a task id and its goal state )"
    R"(as in proto/schema/goal_state.schema.json","type":"object","properties":{"task_id":{"type":"integer"},)"
    R"("goal":{"type":"object"}}})"};

const SchemaDef kSessionSchema{
    "grasp.Session",
    R"({"title":"grasp.Session","description":"A robot's link session came up or went down","type":"object",)"
    R"("properties":{"event":{"type":"string","enum":["up","down"]},"robot":{"type":"string"},)"
    R"("reason":{"type":"string"}}})"};

namespace {
std::string camera_topic(CameraId camera, std::string_view leaf) {
  std::string t(1, '/');
  t += to_string(camera);
  t += '/';
  t += leaf;
  return t;
}
}  // namespace

std::string image_topic(CameraId camera) { return camera_topic(camera, "image"); }
std::string annotations_topic(CameraId camera) { return camera_topic(camera, "annotations"); }
std::string detections_topic(CameraId camera) { return camera_topic(camera, "detections"); }

std::string base64_encode(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    for (int k = 3; k >= 0; --k) out.push_back(kB64[(v >> (6 * k)) & 0x3F]);
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    if (rest == 2) v |= std::uint32_t{bytes[i + 1]} << 8;
    out.push_back(kB64[(v >> 18) & 0x3F]);
    out.push_back(kB64[(v >> 12) & 0x3F]);
    out.push_back(rest == 2 ? kB64[(v >> 6) & 0x3F] : '=');
    out.push_back('=');
  }
  return out;
}

Result<std::vector<std::uint8_t>> base64_decode(std::string_view text) {
  std::array<int, 256> value{};
  value.fill(-1);
  for (std::size_t i = 0; i < kB64.size(); ++i) value[static_cast<unsigned char>(kB64[i])] = static_cast<int>(i);
  if (text.size() % 4 != 0) return make_error(ErrorCode::kInvalidArgument, "base64: length is not a multiple of 4");
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int pad = last ? (text[i + 3] == '=') + (text[i + 2] == '=') : 0;
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      const bool is_pad = k >= 4 - static_cast<std::size_t>(pad);
      const int d = is_pad ? 0 : value[static_cast<unsigned char>(text[i + k])];
      if (d < 0) return make_error(ErrorCode::kInvalidArgument, "base64: bad character at " + std::to_string(i + k));
      v = (v << 6) | static_cast<std::uint32_t>(d);
    }
    out.push_back(static_cast<std::uint8_t>(v >> 16));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>(v >> 8));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(v));
  }
  return out;
}

std::string compressed_image_json(std::uint64_t timestamp_ns, std::string_view frame_id,
                                  std::span<const std::uint8_t> jpeg) {
  // Built by hand: the base64 string is most of the message, and a json DOM would copy it twice.
  const json head = {{"timestamp", time_json(timestamp_ns)}, {"frame_id", frame_id}, {"format", "jpeg"}};
  std::string out = head.dump();
  out.pop_back();  // the closing brace
  out += R"(,"data":")";
  out += base64_encode(jpeg);
  out += "\"}";
  return out;
}

Result<CompressedImage> parse_compressed_image(std::span<const std::uint8_t> bytes) {
  const json j = json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return make_error(ErrorCode::kBadJson, "CompressedImage: not a JSON object");
  CompressedImage img;
  const auto ts = j.find("timestamp");
  if (ts != j.end() && ts->is_object()) {
    img.timestamp_ns = ts->value("sec", std::uint64_t{0}) * 1'000'000'000ULL + ts->value("nsec", std::uint64_t{0});
  }
  img.frame_id = j.value("frame_id", std::string());
  img.format = j.value("format", std::string());
  const auto data = j.find("data");
  if (data == j.end() || !data->is_string()) return make_error(ErrorCode::kInvalidArgument, "CompressedImage: no data");
  auto raw = base64_decode(data->get_ref<const std::string&>());
  if (!raw) return make_error(ErrorCode::kInvalidArgument, "CompressedImage.data: " + raw.error().message);
  img.data = std::move(*raw);
  return img;
}

std::string image_annotations_json(std::uint64_t timestamp_ns, std::span<const Detection> detections, int width,
                                   int height) {
  json points = json::array();
  json texts = json::array();
  const json t = time_json(timestamp_ns);
  const json green = {{"r", 0.1}, {"g", 0.9}, {"b", 0.2}, {"a", 1.0}};
  for (const auto& d : detections) {
    const double x0 = d.box.x_min() * width;
    const double x1 = d.box.x_max() * width;
    const double y0 = d.box.y_min() * height;
    const double y1 = d.box.y_max() * height;
    points.push_back(
        {{"timestamp", t},
         {"type", 2},
         {"points",
          json::array(
              {{{"x", x0}, {"y", y0}}, {{"x", x1}, {"y", y0}}, {{"x", x1}, {"y", y1}}, {{"x", x0}, {"y", y1}}})},
         {"outline_color", green},
         {"outline_colors", json::array()},
         {"fill_color", {{"r", 0}, {"g", 0}, {"b", 0}, {"a", 0}}},
         {"thickness", 2}});
    char logit[16];
    std::snprintf(logit, sizeof logit, "%.2f", d.logit);
    texts.push_back({{"timestamp", t},
                     {"position", {{"x", x0}, {"y", y0 > 14 ? y0 - 4 : y1 + 14}}},
                     {"text", d.label + " " + logit},
                     {"font_size", 12},
                     {"text_color", green},
                     {"background_color", {{"r", 0}, {"g", 0}, {"b", 0}, {"a", 0.6}}}});
  }
  return json{{"circles", json::array()}, {"points", std::move(points)}, {"texts", std::move(texts)}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

}  // namespace grasp::mcap
