#include "detector_factory.hpp"

#include <memory>

#include "grasp/perception/embedded_detector.hpp"
#include "grasp/perception/gdino.hpp"

namespace grasp::host {

namespace hl = grasp::host_link;

hl::DetectorFactory make_factory(const hl::ServeConfig& cfg, const std::string& model_override) {
  if (cfg.detector == "embedded") {
    return []() -> Result<std::unique_ptr<perception::Detector>> {
      auto d = perception::EmbeddedDetector::create();
      if (!d) return d.error();
      return std::unique_ptr<perception::Detector>(std::move(d).value());
    };
  }
#ifdef GRASP_HAVE_TORCH
  nlohmann::json gj = cfg.gdino.is_object() ? cfg.gdino : nlohmann::json::object();
  if (!model_override.empty()) gj["model"] = model_override;
  auto gcfg = perception::gdino_config_from_json(gj);
  if (!gcfg) {
    const Error& e = gcfg.error();
    return [e]() -> Result<std::unique_ptr<perception::Detector>> { return e; };
  }
  return [g = *gcfg]() -> Result<std::unique_ptr<perception::Detector>> {
    auto d = perception::GdinoDetector::create(g);
    if (!d) return d.error();
    return std::unique_ptr<perception::Detector>(std::move(d).value());
  };
#else
  (void)model_override;
  return []() -> Result<std::unique_ptr<perception::Detector>> {
    return make_error(ErrorCode::kUnsupported,
                      "detector \"gdino\": this grasp-host was built without libtorch; use \"embedded\"");
  };
#endif
}

}  // namespace grasp::host
