#include "grasp/app/config.hpp"

#include <nlohmann/json.hpp>

#include "grasp/session/json_reader.hpp"

namespace grasp::app {

using nlohmann::json;
using session::JsonSection;

namespace {

void parse_camera(const JsonSection& parent, std::string_view key, CameraSettings& cam) {
  JsonSection s = parent.section(key, {"backend", "camera_id", "camera_model", "camera_location", "camera_index",
                                       "replay_dir", "width", "height", "fps", "format", "rotate_180"});
  std::string location = cam.select.location ? std::string(hal::to_string(*cam.select.location)) : "any";
  s.choice<CameraBackend>("backend", cam.backend,
                          {{"sim", CameraBackend::kSim},
                           {"libcamera", CameraBackend::kLibcamera},
                           {"replay", CameraBackend::kReplay},
                           {"none", CameraBackend::kNone}})
      .string("camera_id", 4096, cam.select.id)
      .string("camera_model", 255, cam.select.model)
      .choice("camera_location", location, {"any", "front", "back", "external"})
      .integer("camera_index", -1, 15, cam.select.index)
      .string("replay_dir", 4096, cam.replay_dir)
      .integer("width", 64, 4096, cam.capture.width)
      .integer("height", 48, 3072, cam.capture.height)
      .number("fps", 1, 120, cam.capture.fps)
      .choice<hal::PixelFormat>("format", cam.capture.format,
                                {{"yuv420", hal::PixelFormat::kYuv420},
                                 {"rgb24", hal::PixelFormat::kRgb24},
                                 {"bgr24", hal::PixelFormat::kBgr24}})
      .boolean("rotate_180", cam.rotate_180);
  if (hal::CameraLocation l{}; hal::parse_camera_location(location, l)) {
    cam.select.location = l;
  } else {
    cam.select.location.reset();
  }
  if (s.ok() && parent.has(key) && cam.backend == CameraBackend::kReplay && cam.replay_dir.empty()) {
    s.fail("replay_dir", "required when backend is \"replay\"");
  }
}

void parse_servo(const JsonSection& root, ServoSettings& sv) {
  JsonSection s = root.section("servo", {"backend", "gpiod", "sysfs_pwm", "pca9685"});
  s.choice<ServoBackend>("backend", sv.backend,
                         {{"sim", ServoBackend::kSim},
                          {"gpiod", ServoBackend::kGpiod},
                          {"sysfs_pwm", ServoBackend::kSysfsPwm},
                          {"pca9685", ServoBackend::kPca9685}});
  s.section("gpiod", {"chip", "lines", "rt_priority"})
      .string("chip", 255, sv.gpiod_chip)
      .integer("rt_priority", 1, 99, sv.gpiod_rt_priority)
      .integers<unsigned>("lines", 1, 16, 0, 511, sv.gpiod_lines);
  JsonSection p = s.section("sysfs_pwm", {"root", "channels"});
  p.string("root", 4096, sv.sysfs_root);
  if (const json* c = p.array("channels", 1, 16, "[chip, channel] pairs")) {
    std::vector<hal::SysfsPwmChannel> channels;
    for (std::size_t i = 0; i < c->size(); ++i) {
      const std::string pi = p.path("channels") + "[" + std::to_string(i) + "]";
      const json& e = (*c)[i];
      if (!e.is_array() || e.size() != 2) {
        p.fail_at(pi, "must be [chip, channel], got " + session::show_json(e));
        break;
      }
      std::int64_t chip = 0, channel = 0;
      if (!p.integer_value(e[0], pi + "[0]", 0, 63, chip) || !p.integer_value(e[1], pi + "[1]", 0, 63, channel)) break;
      channels.push_back({static_cast<unsigned>(chip), static_cast<unsigned>(channel)});
    }
    if (p.ok()) sv.sysfs_channels = std::move(channels);
  }
  s.section("pca9685", {"bus", "address", "osc_hz", "pwm_hz", "channels"})
      .string("bus", 255, sv.pca9685_bus)
      .integer("address", 0x03, 0x77, sv.pca9685_address)
      .number("osc_hz", 20'000'000, 30'000'000, sv.pca9685_osc_hz)
      .number("pwm_hz", 24, 1526, sv.pca9685_pwm_hz)
      .integer("channels", 1, 16, sv.pca9685_channels);
}

const char* servo_name(ServoBackend b) {
  switch (b) {
    case ServoBackend::kSim:
      return "sim";
    case ServoBackend::kGpiod:
      return "gpiod";
    case ServoBackend::kSysfsPwm:
      return "sysfs_pwm";
    case ServoBackend::kPca9685:
      return "pca9685";
  }
  return "sim";
}
const char* camera_name(CameraBackend b) {
  switch (b) {
    case CameraBackend::kSim:
      return "sim";
    case CameraBackend::kLibcamera:
      return "libcamera";
    case CameraBackend::kReplay:
      return "replay";
    case CameraBackend::kNone:
      return "none";
  }
  return "none";
}

json camera_json(const CameraSettings& c) {
  return {{"backend", camera_name(c.backend)},
          {"camera_id", c.select.id},
          {"camera_model", c.select.model},
          {"camera_location", c.select.location ? std::string(hal::to_string(*c.select.location)) : "any"},
          {"camera_index", c.select.index},
          {"replay_dir", c.replay_dir},
          {"width", c.capture.width},
          {"height", c.capture.height},
          {"fps", c.capture.fps},
          {"format", std::string(hal::to_string(c.capture.format))},
          {"rotate_180", c.rotate_180}};
}

}  // namespace

Result<FwConfig> parse_fw_config(const json& j) {
  FwConfig cfg;
  JsonSection root(j, "", {"loop", "servo", "cameras", "jpeg", "control"});
  root.section("loop", {"rate_hz", "rt_priority", "lock_memory", "cpu", "histogram_max_us"})
      .number("rate_hz", 1, 1000, cfg.loop.rate_hz)
      .integer("rt_priority", 1, 99, cfg.loop.rt_priority)
      .boolean("lock_memory", cfg.loop.lock_memory)
      .integer("cpu", -1, 1023, cfg.loop.cpu)
      .integer("histogram_max_us", 100, 1'000'000, cfg.loop.histogram_max_us);
  parse_servo(root, cfg.servo);
  const JsonSection cameras = root.section("cameras", {"effector", "shelf"});
  parse_camera(cameras, "effector", cfg.effector_camera);
  parse_camera(cameras, "shelf", cfg.shelf_camera);
  root.section("jpeg", {"quality"}).integer("quality", 1, 100, cfg.jpeg_quality);
  if (auto st = root.status(); !st) return st.error();
  if (cfg.effector_camera.backend == CameraBackend::kLibcamera &&
      cfg.shelf_camera.backend == CameraBackend::kLibcamera) {
    if (Status s = hal::check_distinct_selectors(
            {{"cameras.effector", cfg.effector_camera.select}, {"cameras.shelf", cfg.shelf_camera.select}});
        !s) {
      return s.error();
    }
  }
  if (const json* control_j = root.get("control")) {
    auto control = control::parse_control_config(*control_j);
    if (!control) return make_error(control.error().code, "control." + control.error().message);
    cfg.control = std::move(*control);
  }
  if (Status s = validate(cfg.loop); !s) return s.error();
  return cfg;
}

json to_json(const FwConfig& c) {
  json channels = json::array();
  for (const auto& ch : c.servo.sysfs_channels) channels.push_back({ch.chip, ch.channel});
  return {
      {"loop",
       {{"rate_hz", c.loop.rate_hz},
        {"rt_priority", c.loop.rt_priority},
        {"lock_memory", c.loop.lock_memory},
        {"cpu", c.loop.cpu},
        {"histogram_max_us", c.loop.histogram_max_us}}},
      {"servo",
       {{"backend", servo_name(c.servo.backend)},
        {"gpiod",
         {{"chip", c.servo.gpiod_chip}, {"lines", c.servo.gpiod_lines}, {"rt_priority", c.servo.gpiod_rt_priority}}},
        {"sysfs_pwm", {{"root", c.servo.sysfs_root}, {"channels", channels}}},
        {"pca9685",
         {{"bus", c.servo.pca9685_bus},
          {"address", c.servo.pca9685_address},
          {"osc_hz", c.servo.pca9685_osc_hz},
          {"pwm_hz", c.servo.pca9685_pwm_hz},
          {"channels", c.servo.pca9685_channels}}}}},
      {"cameras", {{"effector", camera_json(c.effector_camera)}, {"shelf", camera_json(c.shelf_camera)}}},
      {"jpeg", {{"quality", c.jpeg_quality}}},
      {"control", control::to_json(c.control)},
  };
}

}  // namespace grasp::app
