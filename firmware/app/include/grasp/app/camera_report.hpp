#pragma once
// What `grasp-fw list-cameras` prints, as a pure function of the cameras libcamera lists (so the
// format is tested without a camera). The verb itself is firmware/app/src/cmd_cameras.cpp.
//
//   2 cameras (libcamera v0.3.0):
//   [0] id: /base/soc/i2c0mux/i2c@1/imx219@10
//       model: imx219
//       location: external
//       select with: "camera_model": "imx219"
//       YUV420: 64x64 to 3280x2464; sizes 640x480, 1280x720, ...
//
// With no camera it says so and gives the checks to make (the verb still exits 0).

#include <string>
#include <string_view>
#include <vector>

#include "grasp/hal/camera_selection.hpp"

namespace grasp::app {

std::string format_camera_list(const std::vector<hal::CameraDescriptor>& cameras, std::string_view libcamera_version);

// The shortest config selector that picks cameras[i] alone: camera_model when no other camera
// has that model, else camera_id.
std::string suggested_selector(const std::vector<hal::CameraDescriptor>& cameras, std::size_t i);

}  // namespace grasp::app
