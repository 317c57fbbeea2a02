#pragma once
// What the bring-up verbs share (cmd_common.cpp): the config file as they read it and the servo
// backend it names. Private to the grasp-fw executable.

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "grasp/app/config.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::sim {
class SimWorld;
}

namespace grasp::app::verbs {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitUsage = 2;

struct ToolConfig {
  nlohmann::json file;  // the whole file as read
  FwConfig fw;          // its grasp-fw sections (servo, cameras, control, ...)
  bool sim = false;     // the servo backend is the simulator's
};

// Reads the file and its grasp-fw sections; `backend` "sim" or the file's run.backend "sim"
// select the simulated servo, "hardware" refuses a "sim" servo backend.
Result<ToolConfig> load_tool_config(const std::string& path, const std::string& backend);

// The servo and the clock the moves are paced by: the wall clock for hardware; for the sim an
// instant ManualClock (nothing waits on a simulated arm that no one watches).
struct ToolServo {
  std::shared_ptr<sim::SimWorld> world;
  std::unique_ptr<hal::ServoOutput> servo;
  std::unique_ptr<hal::Clock> clock;
  std::string name;  // "sim", "pca9685", ...
};
Result<ToolServo> make_tool_servo(const ToolConfig& config);

}  // namespace grasp::app::verbs
