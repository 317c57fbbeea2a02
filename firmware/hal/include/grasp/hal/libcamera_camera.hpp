#pragma once
// libcamera backend (PiCam v2 through the Pi ISP, UVC webcams through the uvcvideo pipeline).
// Separate CMake target grasp_hal_libcamera (pkg-config libcamera); this header does not include
// libcamera so nothing above hal/ depends on its version.
//
// Capture follows rpicam-apps: VideoRecording role, YUV420 or RGB888 (BGR in memory), one
// Request per buffer, FrameDurationLimits {1e6/fps, 1e6/fps} µs passed to start(). The
// requestCompleted handler (libcamera's thread) only pushes the request onto a queue; the
// consumer re-queues it with reuse(ReuseBuffers) on release(). When no frame arrives within the
// timeout, the camera is stopped and restarted once (as rpicam-apps does) before kTimeout.

#include <memory>
#include <string>

#include "grasp/hal/camera.hpp"

namespace grasp::hal {

struct LibcameraOptions {
  std::string camera_id;  // libcamera id; empty = the first camera
  unsigned buffer_count = 4;
  bool rotate_180 = false;  // the effector camera is mounted upside down on some arms
};

// No camera: "camera: no libcamera cameras found (checked /dev/media*, /dev/video*) ...".
Result<std::unique_ptr<Camera>> create_libcamera_camera(const LibcameraOptions& options);

}  // namespace grasp::hal
