#pragma once
// The libtorch GroundingDINO backend as a plugin: libgrasp_gdino.so (package grasp-host-gdino)
// exports one C symbol, grasp_gdino_plugin(), returning this table. grasp-host dlopen()s it only
// when the config asks for "gdino", so the core package does not depend on libtorch.
//
// The table passes C++ types (GdinoConfig, Result, std::unique_ptr<Detector>), so host and plugin
// must come from the same build: `abi` changes whenever this table, GdinoConfig, Detector or
// Result change layout, and `grasp_version` must equal the host's (the packages depend on each
// other's exact version). The loader refuses a plugin that disagrees on either, by name.

#include <cstdint>
#include <memory>

#include "grasp/perception/gdino.hpp"

namespace grasp::perception {

inline constexpr std::uint32_t kGdinoPluginAbi = 1;
inline constexpr const char* kGdinoPluginSymbol = "grasp_gdino_plugin";
inline constexpr const char* kGdinoPluginFile = "libgrasp_gdino.so";
inline constexpr const char* kGdinoPluginPackage = "grasp-host-gdino";

struct GdinoPlugin {
  std::uint32_t abi = kGdinoPluginAbi;
  std::uint32_t table_size = sizeof(GdinoPlugin);
  const char* grasp_version = "";
  Result<std::unique_ptr<Detector>> (*create)(const GdinoConfig& config) = nullptr;
};

using GdinoPluginEntry = const GdinoPlugin* (*)();

}  // namespace grasp::perception
