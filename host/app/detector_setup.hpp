#pragma once
// The one place grasp-host builds detectors: `detect` (from its flags) and `serve` (from the
// config, as check-config validates it) both describe what they want as a DetectorSpec and get
// detectors from make_detector() / detector_factory().
//   embedded  perception::EmbeddedDetector, in the core binary
//   gdino     GroundingDINO on libtorch, from the plugin libgrasp_gdino.so (package
//             grasp-host-gdino), dlopen()ed on first use; searched in $GRASP_PLUGIN_DIR when set
//             (and only there), else <grasp-host's dir>/../lib/grasp, else GRASP_PLUGIN_LIBDIR
//   kserve    GroundingDINO on a KServe v2 / Triton server (grasp_kserve)
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/host_link/serve_config.hpp"
#include "grasp/perception/detector.hpp"
#include "grasp/perception/gdino.hpp"
#include "grasp/perception/gdino_plugin.hpp"
#include "grasp/perception/kserve_gdino.hpp"

namespace grasp::host {

struct DetectorSpec {
  std::string kind = "embedded";  // embedded | gdino | kserve
  perception::GdinoConfig gdino;
  perception::KserveConfig kserve;
  std::function<void(std::string_view)> on_warning;  // the embedded detector's; empty: its default
};

// The serve config's detector ("detector" and its "gdino" / "kserve" section; model_override is
// serve's --model). Errors name the section's key.
Result<DetectorSpec> detector_spec_from_config(const host_link::ServeConfig& cfg, const std::string& model_override);

Result<std::unique_ptr<perception::Detector>> make_detector(const DetectorSpec& spec);
// One detector per call (a robot session each), all from the same spec.
host_link::DetectorFactory detector_factory(DetectorSpec spec);

// Where the gdino plugin is looked for, in order.
std::vector<std::filesystem::path> gdino_plugin_search_path();
// The plugin file, first found on the search path (nothing is loaded); kNotFound says which
// directories were searched and which package to install.
Result<std::filesystem::path> find_gdino_plugin();
// The plugin's table, loaded once per process. kNotFound names the directories searched and the
// package to install; kUnsupported names an ABI or version mismatch.
Result<const perception::GdinoPlugin*> load_gdino_plugin();

}  // namespace grasp::host
