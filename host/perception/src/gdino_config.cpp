// Config parsing for the GroundingDINO backend; torch-free so it lives in grasp_perception.
#include <nlohmann/json.hpp>

#include "grasp/perception/gdino.hpp"

namespace grasp::perception {
namespace {

Error bad(const std::string& key, const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, "gdino." + key + ": " + what);
}

}  // namespace

Result<GdinoConfig> gdino_config_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return bad("", "must be an object");
  GdinoConfig c;
  static const char* kKnown[] = {"model",        "vocab",          "device",         "input_width",
                                 "input_height", "text_length",    "box_threshold",  "text_threshold",
                                 "nms_iou",      "max_detections", "dry_run_on_load"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::find(std::begin(kKnown), std::end(kKnown), it.key()) == std::end(kKnown))
      return bad(it.key(), "unknown key");
  }
  for (const char* key : {"model", "vocab"}) {
    if (!j.contains(key) || !j[key].is_string() || j[key].get<std::string>().empty())
      return bad(key, "required, a file path string");
  }
  c.model = j["model"].get<std::string>();
  c.vocab = j["vocab"].get<std::string>();
  if (j.contains("device")) {
    if (!j["device"].is_string()) return bad("device", "must be \"cpu\" or \"cuda\"");
    c.device = j["device"].get<std::string>();
    if (c.device != "cpu" && !c.device.starts_with("cuda"))
      return bad("device", "must be \"cpu\" or \"cuda[:N]\", got \"" + c.device + "\"");
  }
  auto int_in = [&](const char* key, long long lo, long long hi, auto& dst) -> Status {
    if (!j.contains(key)) return {};
    if (!j[key].is_number_integer() || j[key].get<long long>() < lo || j[key].get<long long>() > hi)
      return bad(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    dst = static_cast<std::remove_reference_t<decltype(dst)>>(j[key].get<long long>());
    return {};
  };
  auto num_in = [&](const char* key, double lo, double hi, double& dst) -> Status {
    if (!j.contains(key)) return {};
    if (!j[key].is_number() || j[key].get<double>() < lo || j[key].get<double>() > hi)
      return bad(key, "must be a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    dst = j[key].get<double>();
    return {};
  };
  for (Status s :
       {int_in("input_width", 32, 4096, c.input_width), int_in("input_height", 32, 4096, c.input_height),
        int_in("text_length", 0, static_cast<long long>(kGdinoMaxTextLen), c.text_length),
        int_in("max_detections", 1, 900, c.post.max_detections),
        num_in("box_threshold", 0.0, 1.0, c.post.box_threshold),
        num_in("text_threshold", 0.0, 1.0, c.post.text_threshold), num_in("nms_iou", 0.0, 1.0, c.post.nms_iou)}) {
    if (!s) return s.error();
  }
  if (j.contains("dry_run_on_load")) {
    if (!j["dry_run_on_load"].is_boolean()) return bad("dry_run_on_load", "must be a boolean");
    c.dry_run_on_load = j["dry_run_on_load"].get<bool>();
  }
  return c;
}

}  // namespace grasp::perception
