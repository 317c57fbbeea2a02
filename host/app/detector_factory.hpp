#pragma once
// The detector a host config names (serve, replay): "embedded", or "gdino" with the config's
// "gdino" section (model_override replaces its model) when built with libtorch.
#include <string>

#include "grasp/host_link/serve_config.hpp"
#include "grasp/host_link/server.hpp"

namespace grasp::host {

host_link::DetectorFactory make_factory(const host_link::ServeConfig& cfg, const std::string& model_override);

}  // namespace grasp::host
