// The entry point of libgrasp_gdino.so (see gdino_plugin.hpp); the only symbol it exports.
#include "grasp/perception/gdino_plugin.hpp"

namespace {

grasp::Result<std::unique_ptr<grasp::perception::Detector>> create(const grasp::perception::GdinoConfig& config) {
  auto d = grasp::perception::GdinoDetector::create(config);
  if (!d) return d.error();
  return std::unique_ptr<grasp::perception::Detector>(std::move(d).value());
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const grasp::perception::GdinoPlugin* grasp_gdino_plugin() {
  static const grasp::perception::GdinoPlugin table{grasp::perception::kGdinoPluginAbi,
                                                    sizeof(grasp::perception::GdinoPlugin), GRASP_VERSION, &create};
  return &table;
}
