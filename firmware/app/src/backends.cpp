#include "grasp/app/backends.hpp"

#include "grasp/hal/pca9685.hpp"
#include "grasp/hal/replay_camera.hpp"
#include "grasp/hal/sysfs_pwm.hpp"
#include "grasp/mcap/foxglove.hpp"
#if GRASP_HAVE_GPIOD
#include "grasp/hal/gpiod_servo.hpp"
#endif
#if GRASP_HAVE_LIBCAMERA
#include "grasp/hal/libcamera_camera.hpp"
#endif

namespace grasp::app {

Result<std::unique_ptr<hal::ServoOutput>> make_hardware_servo(const ServoSettings& s, hal::Clock& clock) {
  switch (s.backend) {
    case ServoBackend::kGpiod: {
#if GRASP_HAVE_GPIOD
      hal::GpiodServoOptions o;
      o.chip = s.gpiod_chip;
      o.line_offsets = s.gpiod_lines;
      o.pwm.rt_priority = s.gpiod_rt_priority;
      return hal::create_gpiod_servo(clock, o);
#else
      return make_error(ErrorCode::kUnsupported, "servo.backend gpiod: this grasp-fw was built without libgpiod");
#endif
    }
    case ServoBackend::kSysfsPwm: {
      hal::SysfsPwmOptions o;
      o.root = s.sysfs_root;
      o.channels = s.sysfs_channels;
      auto r = hal::SysfsPwmServo::create(clock, o);
      if (!r) return r.error();
      return std::unique_ptr<hal::ServoOutput>(std::move(*r));
    }
    case ServoBackend::kPca9685: {
      auto dev = hal::open_linux_i2c(s.pca9685_bus, s.pca9685_address);
      if (!dev) return dev.error();
      hal::Pca9685Options o;
      o.channels = s.pca9685_channels;
      o.osc_hz = s.pca9685_osc_hz;
      o.pwm_hz = s.pca9685_pwm_hz;
      auto r = hal::Pca9685Servo::create(clock, std::move(*dev), o);
      if (!r) return r.error();
      return std::unique_ptr<hal::ServoOutput>(std::move(*r));
    }
    case ServoBackend::kSim:
      break;
  }
  return make_error(ErrorCode::kInvalidArgument, "servo.backend sim: no hardware to open; the simulator provides it");
}

namespace {

std::string camera_name(CameraId id) { return "camera " + std::string(to_string(id)); }

#if GRASP_HAVE_LIBCAMERA
hal::LibcameraOptions libcamera_options(const CameraSettings& s, CameraId id) {
  hal::LibcameraOptions o;
  o.name = camera_name(id);
  o.select = s.select;
  o.rotate_180 = s.rotate_180;
  return o;
}
#endif

Result<std::unique_ptr<hal::Camera>> make_other_camera(const CameraSettings& s, hal::Clock& clock, CameraId id) {
  switch (s.backend) {
    case CameraBackend::kLibcamera:
      return make_error(ErrorCode::kUnsupported, "camera backend libcamera: this grasp-fw was built without libcamera");
    case CameraBackend::kReplay: {
      hal::ReplayOptions o;
      o.folder = s.replay_dir;
      o.mcap_topic = mcap::image_topic(id);  // a recording holds both cameras' frames
      auto r = hal::ReplayCamera::create(clock, o);
      if (!r) return r.error();
      return std::unique_ptr<hal::Camera>(std::move(*r));
    }
    case CameraBackend::kSim:
      return make_error(ErrorCode::kInvalidArgument,
                        "camera backend sim: no hardware to open; the simulator provides it");
    case CameraBackend::kNone:
      break;
  }
  return make_error(ErrorCode::kInvalidArgument, "camera backend none: this camera is disabled");
}

}  // namespace

Result<std::unique_ptr<hal::Camera>> make_hardware_camera(const CameraSettings& s, hal::Clock& clock) {
#if GRASP_HAVE_LIBCAMERA
  if (s.backend == CameraBackend::kLibcamera) {
    auto o = libcamera_options(s, CameraId::kEffector);
    o.name = "camera";
    return hal::create_libcamera_camera(o);
  }
#endif
  return make_other_camera(s, clock, CameraId::kEffector);
}

std::vector<OpenedCamera> open_hardware_cameras(const FwConfig& fw, hal::Clock& clock) {
  std::vector<OpenedCamera> out;
  [[maybe_unused]] std::vector<std::size_t> libcamera_slots;
#if GRASP_HAVE_LIBCAMERA
  std::vector<hal::LibcameraOptions> libcamera;
#endif
  for (auto [s, id] :
       {std::pair{&fw.effector_camera, CameraId::kEffector}, std::pair{&fw.shelf_camera, CameraId::kShelf}}) {
    if (s->backend == CameraBackend::kNone || s->backend == CameraBackend::kSim) continue;
#if GRASP_HAVE_LIBCAMERA
    if (s->backend == CameraBackend::kLibcamera) {
      libcamera_slots.push_back(out.size());
      libcamera.push_back(libcamera_options(*s, id));
      out.push_back({id, make_error(ErrorCode::kInternal, camera_name(id) + ": not opened")});
      continue;
    }
#endif
    auto cam = make_other_camera(*s, clock, id);
    if (!cam) {
      // The backends name themselves "camera: "; here the name says which camera it is.
      std::string_view what = cam.error().message;
      if (what.rfind("camera: ", 0) == 0) what.remove_prefix(8);
      cam = make_error(cam.error().code, camera_name(id) + ": " + std::string(what));
    }
    out.push_back({id, std::move(cam)});
  }
#if GRASP_HAVE_LIBCAMERA
  auto opened = hal::create_libcamera_cameras(libcamera);
  for (std::size_t i = 0; i < opened.size(); ++i) out[libcamera_slots[i]].camera = std::move(opened[i]);
#endif
  return out;
}

}  // namespace grasp::app
