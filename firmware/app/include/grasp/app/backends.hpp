#pragma once
// Builds the hardware backends a FwConfig names. Start-up only (allocates, opens devices).
// The "sim" backends are not built here: the simulator (firmware/sim) constructs them and
// hands them to the loop, so asking this factory for "sim" is an error saying so.

#include <memory>

#include "grasp/app/config.hpp"
#include "grasp/hal/camera.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"

namespace grasp::app {

Result<std::unique_ptr<hal::ServoOutput>> make_hardware_servo(const ServoSettings& settings, hal::Clock& clock);
Result<std::unique_ptr<hal::Camera>> make_hardware_camera(const CameraSettings& settings, hal::Clock& clock);

}  // namespace grasp::app
