#pragma once
// Builds the hardware backends a FwConfig names. Start-up only (allocates, opens devices).
// The "sim" backends are not built here: the simulator (firmware/sim) constructs them and
// hands them to the loop, so asking this factory for "sim" is an error saying so.

#include <memory>
#include <vector>

#include "grasp/app/config.hpp"
#include "grasp/hal/camera.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::app {

Result<std::unique_ptr<hal::ServoOutput>> make_hardware_servo(const ServoSettings& settings, hal::Clock& clock);
// One camera on its own (a libcamera one still goes through the process's one CameraManager).
Result<std::unique_ptr<hal::Camera>> make_hardware_camera(const CameraSettings& settings, hal::Clock& clock);

// One configured hardware camera, opened and not yet configured.
struct OpenedCamera {
  CameraId id;
  Result<std::unique_ptr<hal::Camera>> camera;
};

// Opens every hardware camera of the config at once (libcamera and replay; sim and none are
// skipped), effector first: what `run` and `probe` both do. The libcamera ones are opened together
// through the one CameraManager (hal::create_libcamera_cameras), so two that resolve to the same
// device are both refused. Every error message starts with "camera effector: " or "camera shelf: ".
std::vector<OpenedCamera> open_hardware_cameras(const FwConfig& fw, hal::Clock& clock);

}  // namespace grasp::app
