// The libcamera backend's process-wide CameraManager, the camera list and the opening of several
// cameras at once (libcamera_camera.hpp). Builds against Debian's 0.0.3 and >= 0.2: the calls used
// here (cameras(), properties().get() returning std::optional, StreamFormats) are the same in both.
#include <condition_variable>
#include <mutex>

#include <libcamera/libcamera.h>
#include <libcamera/property_ids.h>

#include "libcamera_internal.hpp"

namespace grasp::hal {

namespace lc = libcamera;

namespace {

// `alive` spans the manager's whole life, construction to the end of its destructor: a new one is
// built only once the old one is fully gone, so two never coexist even when the last camera is
// destroyed on one thread while another thread acquires.
struct ManagerSlot {
  std::mutex mu;
  std::condition_variable gone;
  std::weak_ptr<LibcameraManager> current;
  bool alive = false;
};

ManagerSlot& slot() {
  static ManagerSlot s;
  return s;
}

constexpr const char* kNoCamera =
    ": no libcamera cameras found (checked /dev/media* and /dev/video*; PiCam: camera_auto_detect=1 in config.txt "
    "and the ribbon seated in the CSI port; UVC webcam: plugged in? see `grasp-fw list-cameras`)";

std::optional<CameraLocation> location_of(const lc::Camera& cam) {
  const auto loc = cam.properties().get(lc::properties::Location);
  if (!loc) return std::nullopt;
  switch (*loc) {
    case lc::properties::CameraLocationFront:
      return CameraLocation::kFront;
    case lc::properties::CameraLocationBack:
      return CameraLocation::kBack;
    case lc::properties::CameraLocationExternal:
      return CameraLocation::kExternal;
    default:
      return std::nullopt;
  }
}

CameraDescriptor describe_camera(lc::Camera& cam, bool with_formats) {
  CameraDescriptor d;
  d.id = cam.id();
  d.model = cam.properties().get(lc::properties::Model).value_or("");
  d.location = location_of(cam);
  if (!with_formats) return d;
  std::vector<lc::StreamRole> roles{lc::StreamRole::VideoRecording};
  const std::unique_ptr<lc::CameraConfiguration> config = cam.generateConfiguration(roles);
  if (!config || config->empty()) return d;
  const lc::StreamFormats& formats = config->at(0).formats();
  for (const lc::PixelFormat& pf : formats.pixelformats()) {
    CameraFormatInfo f;
    f.pixel_format = pf.toString();
    for (const lc::Size& s : formats.sizes(pf)) f.sizes.push_back({s.width, s.height});
    const lc::SizeRange range = formats.range(pf);
    f.min_size = {range.min.width, range.min.height};
    f.max_size = {range.max.width, range.max.height};
    d.formats.push_back(std::move(f));
  }
  return d;
}

}  // namespace

LibcameraManager::~LibcameraManager() {
  manager_->stop();
  manager_.reset();
  ManagerSlot& s = slot();
  {
    std::lock_guard lock(s.mu);
    s.alive = false;
  }
  s.gone.notify_all();
}

Result<std::shared_ptr<LibcameraManager>> acquire_libcamera_manager() {
  ManagerSlot& s = slot();
  std::unique_lock lock(s.mu);
  for (;;) {
    if (auto current = s.current.lock()) return current;
    if (!s.alive) break;
    s.gone.wait(lock);  // the last holder is destroying the previous manager right now
  }
  s.alive = true;
  auto cm = std::make_unique<lc::CameraManager>();
  if (const int rc = cm->start(); rc < 0) {
    cm.reset();
    s.alive = false;
    s.gone.notify_all();
    return make_error(ErrorCode::kIo, "libcamera: CameraManager failed to start (" + std::to_string(rc) + ")");
  }
  auto manager = std::make_shared<LibcameraManager>(std::move(cm));
  s.current = manager;
  return manager;
}

std::string libcamera_version() { return lc::CameraManager::version(); }

Result<std::vector<CameraDescriptor>> list_libcamera_cameras(LibcameraManager& manager) {
  std::vector<CameraDescriptor> out;
  for (const auto& cam : manager.get().cameras()) out.push_back(describe_camera(*cam, true));
  return out;
}

std::vector<Result<std::unique_ptr<Camera>>> create_libcamera_cameras(const std::vector<LibcameraOptions>& options) {
  std::vector<Result<std::unique_ptr<Camera>>> out;
  out.reserve(options.size());
  for (const auto& o : options) {
    if (o.buffer_count < 2 || o.buffer_count > 16) {
      out.emplace_back(make_error(ErrorCode::kInvalidArgument, o.name + ": buffer_count must be in [2, 16]"));
    } else {
      out.emplace_back(make_error(ErrorCode::kInternal, o.name + ": not opened"));
    }
  }
  std::vector<std::size_t> pending;  // the options still to open, and their requests
  std::vector<CameraRequest> requests;
  for (std::size_t i = 0; i < options.size(); ++i) {
    if (out[i].error().code != ErrorCode::kInternal) continue;
    pending.push_back(i);
    requests.push_back({options[i].name, options[i].select});
  }
  if (pending.empty()) return out;
  auto manager = acquire_libcamera_manager();
  if (!manager) {
    for (const std::size_t i : pending)
      out[i] = make_error(manager.error().code, options[i].name + ": " + manager.error().message);
    return out;
  }
  const std::vector<std::shared_ptr<lc::Camera>> cameras = (*manager)->get().cameras();
  if (cameras.empty()) {
    for (const std::size_t i : pending) out[i] = make_error(ErrorCode::kNotFound, options[i].name + kNoCamera);
    return out;
  }
  std::vector<CameraDescriptor> present;
  present.reserve(cameras.size());
  for (const auto& cam : cameras) present.push_back(describe_camera(*cam, false));
  const auto resolved = resolve_cameras(present, requests);
  for (std::size_t r = 0; r < pending.size(); ++r) {
    const LibcameraOptions& o = options[pending[r]];
    if (!resolved[r]) {
      out[pending[r]] = resolved[r].error();
      continue;
    }
    const std::shared_ptr<lc::Camera>& cam = cameras[*resolved[r]];
    if (cam->acquire() < 0) {
      out[pending[r]] = make_error(ErrorCode::kIo, o.name + ": " + cam->id() + " is in use by another process");
      continue;
    }
    out[pending[r]] = make_libcamera_camera(*manager, cam, o, describe(present[*resolved[r]]));
  }
  return out;
}

Result<std::unique_ptr<Camera>> create_libcamera_camera(const LibcameraOptions& options) {
  auto all = create_libcamera_cameras({options});
  return std::move(all.front());
}

}  // namespace grasp::hal
