#include "detector_setup.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

#include "grasp/kserve/kserve_detector.hpp"
#include "grasp/perception/embedded_detector.hpp"

#ifndef GRASP_PLUGIN_LIBDIR
#define GRASP_PLUGIN_LIBDIR "/usr/lib/grasp"
#endif

namespace grasp::host {
namespace {

namespace gp = grasp::perception;

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

Result<const gp::GdinoPlugin*> open_plugin() {
  auto found = find_gdino_plugin();
  if (!found) return found.error();
  const std::filesystem::path file = *found;
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    return make_error(ErrorCode::kUnsupported, "detector \"gdino\": cannot load " + file.string() + ": " +
                                                   (why ? why : "dlopen failed") + " (reinstall " +
                                                   gp::kGdinoPluginPackage + ")");
  }
  // Never dlclose()d: detectors made by it live as long as the process.
  void* sym = dlsym(handle, gp::kGdinoPluginSymbol);
  if (!sym)
    return make_error(ErrorCode::kUnsupported, "detector \"gdino\": " + file.string() + " has no " +
                                                   gp::kGdinoPluginSymbol + "(): not a GRASP plugin");
  gp::GdinoPluginEntry entry = nullptr;
  static_assert(sizeof(entry) == sizeof(sym));
  std::memcpy(&entry, &sym, sizeof(entry));
  const gp::GdinoPlugin* table = entry();
  if (!table || table->abi != gp::kGdinoPluginAbi || table->table_size != sizeof(gp::GdinoPlugin) || !table->create)
    return make_error(ErrorCode::kUnsupported, "detector \"gdino\": " + file.string() + " speaks plugin ABI " +
                                                   (table ? std::to_string(table->abi) : std::string("?")) +
                                                   ", this grasp-host ABI " + std::to_string(gp::kGdinoPluginAbi) +
                                                   ": install the " + gp::kGdinoPluginPackage +
                                                   " of the same version as grasp-host");
  if (std::strcmp(table->grasp_version, GRASP_VERSION) != 0)
    return make_error(ErrorCode::kUnsupported, "detector \"gdino\": " + file.string() + " is version " +
                                                   table->grasp_version + ", grasp-host is " GRASP_VERSION +
                                                   ": install the " + gp::kGdinoPluginPackage + " of the same version");
  return table;
}

}  // namespace

Result<std::filesystem::path> find_gdino_plugin() {
  std::string tried;
  for (const auto& dir : gdino_plugin_search_path()) {
    const auto file = dir / gp::kGdinoPluginFile;
    std::error_code ec;
    if (std::filesystem::exists(file, ec)) return file;
    tried += (tried.empty() ? "" : ", ") + dir.string();
  }
  return make_error(ErrorCode::kNotFound, std::string("detector \"gdino\": the GroundingDINO plugin ") +
                                              gp::kGdinoPluginFile + " is not installed (looked in " + tried +
                                              "): apt install " + gp::kGdinoPluginPackage +
                                              ", or use \"embedded\" or \"kserve\"");
}

std::vector<std::filesystem::path> gdino_plugin_search_path() {
  if (const char* env = std::getenv("GRASP_PLUGIN_DIR"); env && *env) return {env};
  std::vector<std::filesystem::path> dirs;
  if (const auto exe = executable_dir(); !exe.empty())
    dirs.push_back((exe / ".." / "lib" / "grasp").lexically_normal());
  const std::filesystem::path libdir = GRASP_PLUGIN_LIBDIR;
  if (dirs.empty() || dirs.front() != libdir) dirs.push_back(libdir);
  return dirs;
}

Result<const gp::GdinoPlugin*> load_gdino_plugin() {
  // Cached per search path, so a test can point GRASP_PLUGIN_DIR elsewhere and see the difference.
  static std::mutex mu;
  static std::vector<std::pair<std::vector<std::filesystem::path>, const gp::GdinoPlugin*>> loaded;
  std::lock_guard lock(mu);
  const auto path = gdino_plugin_search_path();
  for (const auto& [p, table] : loaded)
    if (p == path) return table;
  auto t = open_plugin();
  if (t) loaded.emplace_back(path, *t);
  return t;
}

Result<DetectorSpec> detector_spec_from_config(const host_link::ServeConfig& cfg, const std::string& model_override) {
  DetectorSpec spec;
  spec.kind = cfg.detector;
  if (spec.kind == "gdino") {
    nlohmann::json gj = cfg.gdino.is_object() ? cfg.gdino : nlohmann::json::object();
    if (!model_override.empty()) gj["model"] = model_override;
    auto g = gp::gdino_config_from_json(gj);
    if (!g) return g.error();
    spec.gdino = std::move(*g);
  } else if (spec.kind == "kserve") {
    auto k = gp::kserve_config_from_json(cfg.kserve.is_object() ? cfg.kserve : nlohmann::json::object());
    if (!k) return k.error();
    spec.kserve = std::move(*k);
  }
  return spec;
}

Result<std::unique_ptr<gp::Detector>> make_detector(const DetectorSpec& spec) {
  if (spec.kind == "embedded") {
    gp::EmbeddedDetectorConfig cfg;
    if (spec.on_warning) cfg.on_warning = spec.on_warning;
    auto d = gp::EmbeddedDetector::create(cfg);
    if (!d) return d.error();
    return std::unique_ptr<gp::Detector>(std::move(d).value());
  }
  if (spec.kind == "gdino") {
    auto plugin = load_gdino_plugin();
    if (!plugin) return plugin.error();
    return (*plugin)->create(spec.gdino);
  }
  if (spec.kind == "kserve") {
    auto d = kserve::KserveDetector::create(spec.kserve);
    if (!d) return d.error();
    return std::unique_ptr<gp::Detector>(std::move(d).value());
  }
  return make_error(ErrorCode::kInvalidArgument,
                    "detector: \"" + spec.kind + "\" is not one of \"embedded\", \"gdino\", \"kserve\"");
}

host_link::DetectorFactory detector_factory(DetectorSpec spec) {
  return [spec = std::move(spec)] { return make_detector(spec); };
}

}  // namespace grasp::host
