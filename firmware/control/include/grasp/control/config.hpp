#pragma once
// The control section of grasp-fw's JSON config: controller, selection, FSM and arm.
// Every parameter has a default (firmware/control/default_config.json is exactly
// to_json(ControlConfig{})). parse_control_config validates at load: an error names the
// key and the allowed range, e.g.
//   "controller.alpha: must be in [0, 0.99], got 1.2"
// and unknown keys are errors ("controller.alpah: unknown key (allowed: deadband, ...)"), so
// typos cannot pass silently (the wording: grasp/session/json_reader.hpp). Parsing
// allocates: call it at start-up, not in the loop.

#include <nlohmann/json_fwd.hpp>

#include "grasp/control/arm.hpp"
#include "grasp/control/controller.hpp"
#include "grasp/control/selection.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::control {

struct ControlConfig {
  ControllerConfig controller;
  SelectionConfig selection;
  FsmConfig fsm;
  ArmConfig arm = default_arm_config();
};

// Missing keys keep their defaults; present keys are type- and range-checked.
// `j` is the control section itself (an object with keys controller, selection, fsm, arm).
Result<ControlConfig> parse_control_config(const nlohmann::json& j);

nlohmann::json to_json(const ControlConfig& cfg);

}  // namespace grasp::control
