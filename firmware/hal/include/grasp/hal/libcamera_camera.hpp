#pragma once
// libcamera backend (PiCam v2 through the Pi ISP, UVC webcams through the uvcvideo pipeline).
// Separate CMake target grasp_hal_libcamera (pkg-config libcamera); this header does not include
// libcamera so nothing above hal/ depends on its version.
//
// One CameraManager per process. libcamera aborts the process (LOG(Camera, Fatal)) when a second
// CameraManager is constructed, so every camera, list and probe goes through the shared handle of
// acquire_libcamera_manager(): each camera holds it, so the manager outlives the last camera, and
// it is stopped and destroyed when the last holder lets go. A later acquire() starts a new one.
//
// Capture follows rpicam-apps: VideoRecording role, YUV420 or RGB888 (BGR in memory), one
// Request per buffer, FrameDurationLimits {1e6/fps, 1e6/fps} µs passed to start(). The
// requestCompleted handler (libcamera's thread) only pushes the request onto a queue; the
// consumer re-queues it with reuse(ReuseBuffers) on release(). When no frame arrives within the
// timeout, the camera is stopped and restarted once (as rpicam-apps does) before kTimeout.

#include <memory>
#include <string>
#include <vector>

#include "grasp/hal/camera.hpp"
#include "grasp/hal/camera_selection.hpp"

namespace grasp::hal {

// The process's started libcamera::CameraManager (opaque here). Thread-safe.
class LibcameraManager;
Result<std::shared_ptr<LibcameraManager>> acquire_libcamera_manager();

// The libcamera library's own version string ("v0.0.3", "v0.3.0+rpt...").
std::string libcamera_version();

// The cameras the manager sees, in its order, with their video formats and sizes. An empty list
// is not an error (a machine with no camera).
Result<std::vector<CameraDescriptor>> list_libcamera_cameras(LibcameraManager& manager);

struct LibcameraOptions {
  std::string name = "camera";  // how errors name this camera ("camera effector: ...")
  CameraSelector select;        // which device (camera_selection.hpp); any = the only camera
  unsigned buffer_count = 4;
  bool rotate_180 = false;  // the effector camera is mounted upside down on some arms
};

// Opens all the cameras at once through the one manager: the selectors are resolved together
// (resolve_cameras: two that resolve to the same device are both refused), then each device is
// acquired. One result per option, in order; every error message starts with the option's name.
// No camera: "<name>: no libcamera cameras found (checked /dev/media* and /dev/video*; ...)".
std::vector<Result<std::unique_ptr<Camera>>> create_libcamera_cameras(const std::vector<LibcameraOptions>& options);

// One camera, as create_libcamera_cameras({options}).
Result<std::unique_ptr<Camera>> create_libcamera_camera(const LibcameraOptions& options);

}  // namespace grasp::hal
