#pragma once
// The grasp-fw config file for `grasp-fw run --backend sim` (what `grasp-bench sim-config`
// writes and `./grasp demo` starts the firmware daemon with): the firmware's own JSON format
// (firmware/app/config.hpp + the daemon's link/run/calibration sections) filled with the values
// that match the simulated arm — control_config_for_sim() for the control section and the
// homography fitted from rendered markers for the calibration — so the daemon drives the sim
// exactly as the in-process runner does. Nothing here is specific to a task.

#include <cstdint>

#include <nlohmann/json.hpp>

#include "grasp/proto/result.hpp"

namespace grasp::experiments {

struct FwSimConfigOptions {
  std::int64_t reply_latency_ms = 100;  // lockstep: capture -> reply (simulated)
  double effector_fps = 15.0;
  double shelf_period_s = 1.0;  // a shelf frame (for S) every this many simulated seconds (fps >= 1)
  std::uint64_t sim_seed = 1;
};

Result<nlohmann::json> firmware_sim_config(const FwSimConfigOptions& options);

// The grasp-host config (host/link serve_config.hpp) for serving that sim: the planner's
// workspace is the sim shelf's layout as the shelf camera sees it, so the goal regions the host
// plans are the compartments in the shelf frames it scores S on (the default layout assumes
// the shelf fills the image).
Result<nlohmann::json> host_sim_config(const FwSimConfigOptions& options);

}  // namespace grasp::experiments
