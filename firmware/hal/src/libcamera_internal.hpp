#pragma once
// Private to the libcamera backend (libcamera_manager.cpp, libcamera_camera.cpp): the shared
// manager's definition and the camera's constructor. Includes libcamera, so only these two files
// see it.

#include <memory>

#include <libcamera/libcamera.h>

#include "grasp/hal/libcamera_camera.hpp"

namespace grasp::hal {

// Owns the started CameraManager. Its destructor stops and destroys the manager, then lets
// acquire_libcamera_manager() construct the next one (never two at the same time).
class LibcameraManager {
 public:
  explicit LibcameraManager(std::unique_ptr<libcamera::CameraManager> manager) : manager_(std::move(manager)) {}
  ~LibcameraManager();
  LibcameraManager(const LibcameraManager&) = delete;
  LibcameraManager& operator=(const LibcameraManager&) = delete;

  libcamera::CameraManager& get() noexcept { return *manager_; }

 private:
  std::unique_ptr<libcamera::CameraManager> manager_;
};

// `camera` is acquired; the returned Camera releases it, and holds `manager` until then.
// `device` is what Camera::device() reports.
std::unique_ptr<Camera> make_libcamera_camera(std::shared_ptr<LibcameraManager> manager,
                                              std::shared_ptr<libcamera::Camera> camera, LibcameraOptions options,
                                              std::string device);

}  // namespace grasp::hal
