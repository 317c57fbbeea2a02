#pragma once
// Which device each configured camera is: a pure function over the cameras present (what
// libcamera's CameraManager lists, in its order) and the selectors of the config. No libcamera
// here, so the rules are unit-tested without a device; the libcamera backend and `grasp-fw
// list-cameras` fill CameraDescriptor from the manager.
//
// A selector names a camera by any combination of
//   id        libcamera's camera id, exactly ("/base/soc/i2c0mux/i2c@1/imx219@10" for a PiCam on a
//             Pi 4B's CSI port; "<usb controller>-<port>:<config>.<interface>-<vid>:<pid>" for UVC),
//   model     libcamera's Model property, exactly ("imx219" for a PiCam v2; the USB product name,
//             e.g. "HD Pro Webcam C920", for a UVC webcam),
//   location  libcamera's Location property (front, back, external; UVC webcams are external
//             unless the USB port reports itself "fixed"),
//   index     the position among the cameras that match the other criteria (0 = the first).
// All given criteria must hold; a selector with none matches every camera.
//
// resolve_cameras() resolves all configured cameras together:
//   1. A selector that matches no camera is kNotFound; the message lists the cameras present.
//   2. A selector that matches exactly one camera takes it.
//   3. A selector that matches several takes the one left once the cameras taken in step 2 by the
//      other selectors are removed; none left or several left is an error naming them.
//   4. Two selectors that end on the same camera are both refused (kInvalidArgument), each error
//      naming the other, since two capture threads cannot share one device.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/result.hpp"

namespace grasp::hal {

enum class CameraLocation : std::uint8_t { kFront, kBack, kExternal };
std::string_view to_string(CameraLocation location) noexcept;
bool parse_camera_location(std::string_view text, CameraLocation& out) noexcept;

struct CameraSize {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  bool operator==(const CameraSize&) const = default;
};

// One pixel format a camera offers for video, with its sizes: the discrete ones it lists, and the
// range it accepts (min == max == {0, 0} when the pipeline gives no range).
struct CameraFormatInfo {
  std::string pixel_format;  // libcamera's name: "YUV420", "RGB888", "MJPEG", "YUYV"
  std::vector<CameraSize> sizes;
  CameraSize min_size;
  CameraSize max_size;
};

struct CameraDescriptor {
  std::string id;
  std::string model;                       // empty when the pipeline sets no Model property
  std::optional<CameraLocation> location;  // nullopt when the pipeline sets no Location property
  std::vector<CameraFormatInfo> formats;   // for the video role; empty when it could not be queried
};

struct CameraSelector {
  std::string id;                          // empty: any
  std::string model;                       // empty: any
  std::optional<CameraLocation> location;  // nullopt: any
  int index = -1;                          // -1: any
  [[nodiscard]] bool any() const noexcept { return id.empty() && model.empty() && !location && index < 0; }
  bool operator==(const CameraSelector&) const = default;
};

// "id '/base/...'", "model 'imx219', location external", "index 1", "any camera".
std::string describe(const CameraSelector& selector);
// "id '/base/...' (model 'imx219', location external)".
std::string describe(const CameraDescriptor& camera);

struct CameraRequest {
  std::string name;  // how errors name this camera, e.g. "camera effector"
  CameraSelector selector;
};

// One entry per request, in order: the index into `present` of the camera it resolved to, or the
// error, whose message starts with the request's name.
std::vector<Result<std::size_t>> resolve_cameras(const std::vector<CameraDescriptor>& present,
                                                 const std::vector<CameraRequest>& requests);

// The check that needs no device (config time): two requests with equal selectors, or with the same
// id, can only resolve to the same camera. The error names the second request and the first.
Status check_distinct_selectors(const std::vector<CameraRequest>& requests);

}  // namespace grasp::hal
