#include "grasp/perception/scene_state.hpp"

#include <cmath>
#include <fstream>
#include <string>
#include <system_error>

namespace grasp::perception {

nlohmann::json detection_to_json(const Detection& d) {
  return nlohmann::json{{"label", d.label}, {"box", {d.box.cx, d.box.cy, d.box.w, d.box.h}}, {"logit", d.logit}};
}

nlohmann::json detections_to_json(std::span<const Detection> detections) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& d : detections) arr.push_back(detection_to_json(d));
  return nlohmann::json{{"detections", std::move(arr)}};
}

nlohmann::json scene_state_to_json(const SceneState& s) {
  nlohmann::json j = detections_to_json(s.detections);
  j["frame"] = s.frame;
  j["camera"] = std::string(to_string(s.camera));
  j["timestamp_us"] = s.timestamp_us;
  j["width"] = s.width;
  j["height"] = s.height;
  return j;
}

namespace {

Error field_error(const std::string& field, const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, field + ": " + what);
}

Result<Detection> detection_at(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return field_error(where, "must be an object");
  Detection d;
  if (!j.contains("label") || !j["label"].is_string()) return field_error(where + ".label", "must be a string");
  d.label = j["label"].get<std::string>();
  if (!j.contains("box") || !j["box"].is_array() || j["box"].size() != 4)
    return field_error(where + ".box", "must be an array of 4 numbers [cx,cy,w,h]");
  double v[4];
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& e = j["box"][i];
    if (!e.is_number() || !std::isfinite(e.get<double>()))
      return field_error(where + ".box[" + std::to_string(i) + "]", "must be a finite number");
    v[i] = e.get<double>();
  }
  if (v[2] < 0 || v[3] < 0) return field_error(where + ".box", "w and h must be >= 0");
  d.box = Box{v[0], v[1], v[2], v[3]};
  if (!j.contains("logit") || !j["logit"].is_number()) return field_error(where + ".logit", "must be a number");
  d.logit = j["logit"].get<double>();
  if (!(d.logit >= 0.0 && d.logit <= 1.0))
    return field_error(where + ".logit", "must be in [0,1], got " + std::to_string(d.logit));
  return d;
}

}  // namespace

Result<Detection> detection_from_json(const nlohmann::json& j) { return detection_at(j, "detection"); }

Result<SceneState> scene_state_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return field_error("scene state", "must be an object");
  SceneState s;
  if (j.contains("frame")) {
    if (!j["frame"].is_number_unsigned()) return field_error("frame", "must be a non-negative integer");
    s.frame = j["frame"].get<std::uint64_t>();
  }
  if (j.contains("camera")) {
    if (!j["camera"].is_string() || !parse_camera_id(j["camera"].get<std::string>(), s.camera))
      return field_error("camera", "must be \"effector\" or \"shelf\"");
  }
  if (j.contains("timestamp_us")) {
    if (!j["timestamp_us"].is_number_integer()) return field_error("timestamp_us", "must be an integer");
    s.timestamp_us = j["timestamp_us"].get<std::int64_t>();
  }
  for (const char* key : {"width", "height"}) {
    if (!j.contains(key)) continue;
    if (!j[key].is_number_integer() || j[key].get<long long>() < 0 || j[key].get<long long>() > 1 << 16)
      return field_error(key, "must be an integer in [0, 65536]");
    (std::string(key) == "width" ? s.width : s.height) = j[key].get<int>();
  }
  if (!j.contains("detections") || !j["detections"].is_array()) return field_error("detections", "must be an array");
  for (std::size_t i = 0; i < j["detections"].size(); ++i) {
    auto d = detection_at(j["detections"][i], "detections[" + std::to_string(i) + "]");
    if (!d) return d.error();
    s.detections.push_back(std::move(d).value());
  }
  return s;
}

Status write_scene_state(const std::filesystem::path& path, const SceneState& state) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return make_error(ErrorCode::kIo, "cannot open " + tmp.string() + " for writing");
    out << scene_state_to_json(state).dump() << '\n';
    if (!out.flush()) return make_error(ErrorCode::kIo, "cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    return make_error(ErrorCode::kIo, "cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  return {};
}

}  // namespace grasp::perception
