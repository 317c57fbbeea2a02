#include "grasp/app/config.hpp"

#include <initializer_list>
#include <set>

#include <nlohmann/json.hpp>

namespace grasp::app {

using nlohmann::json;

namespace {

std::string fmt_num(double v) {
  std::string s = std::to_string(v);
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  return s;
}

// Walks one JSON object, checking types and ranges; the first problem wins.
class Section {
 public:
  Section(const json& j, std::string path, std::initializer_list<const char*> known, Status& status)
      : j_(j), path_(std::move(path)), status_(status) {
    if (!status_) return;
    if (!j_.is_object()) {
      fail(path_.empty() ? "config" : path_, "must be an object");
      return;
    }
    std::set<std::string> k(known.begin(), known.end());
    for (const auto& [key, _] : j_.items()) {
      if (!k.count(key)) {
        fail(key_path(key), "unknown key");
        return;
      }
    }
  }

  std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool has(const char* key) const { return status_ && j_.contains(key); }
  const json& at(const char* key) const { return j_.at(key); }

  void number(const char* key, double& out, double lo, double hi) {
    if (!has(key)) return;
    const json& v = j_.at(key);
    if (!v.is_number()) return fail(key_path(key), "must be a number in [" + fmt_num(lo) + ", " + fmt_num(hi) + "]");
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi)) {
      return fail(key_path(key), "must be in [" + fmt_num(lo) + ", " + fmt_num(hi) + "], got " + fmt_num(d));
    }
    out = d;
  }
  template <typename Int>
  void integer(const char* key, Int& out, long long lo, long long hi) {
    if (!has(key)) return;
    const json& v = j_.at(key);
    if (!v.is_number_integer()) {
      return fail(key_path(key), "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    const long long d = v.get<long long>();
    if (d < lo || d > hi) {
      return fail(key_path(key),
                  "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(d));
    }
    out = static_cast<Int>(d);
  }
  void boolean(const char* key, bool& out) {
    if (!has(key)) return;
    if (!j_.at(key).is_boolean()) return fail(key_path(key), "must be true or false");
    out = j_.at(key).get<bool>();
  }
  void string(const char* key, std::string& out, std::size_t max_len = 4096) {
    if (!has(key)) return;
    if (!j_.at(key).is_string()) return fail(key_path(key), "must be a string");
    out = j_.at(key).get<std::string>();
    if (out.size() > max_len) fail(key_path(key), "must be at most " + std::to_string(max_len) + " characters");
  }
  template <typename E>
  void choice(const char* key, E& out, std::initializer_list<std::pair<const char*, E>> options) {
    if (!has(key)) return;
    std::string allowed;
    for (const auto& [name, _] : options) allowed += (allowed.empty() ? "" : ", ") + std::string(name);
    const json& v = j_.at(key);
    if (v.is_string()) {
      for (const auto& [name, value] : options) {
        if (v.get<std::string>() == name) {
          out = value;
          return;
        }
      }
    }
    fail(key_path(key), "must be one of " + allowed + ", got " + v.dump());
  }
  void fail(const std::string& where, const std::string& what) {
    if (status_) status_ = make_error(ErrorCode::kInvalidArgument, where + ": " + what);
  }

 private:
  const json& j_;
  std::string path_;
  Status& status_;
};

void parse_camera(const json& j, const std::string& path, CameraSettings& cam, Status& st) {
  Section s(j, path, {"backend", "camera_id", "replay_dir", "width", "height", "fps", "format", "rotate_180"}, st);
  s.choice<CameraBackend>("backend", cam.backend,
                          {{"sim", CameraBackend::kSim},
                           {"libcamera", CameraBackend::kLibcamera},
                           {"replay", CameraBackend::kReplay},
                           {"none", CameraBackend::kNone}});
  s.string("camera_id", cam.camera_id);
  s.string("replay_dir", cam.replay_dir);
  s.integer("width", cam.capture.width, 64, 4096);
  s.integer("height", cam.capture.height, 48, 3072);
  s.number("fps", cam.capture.fps, 1, 120);
  s.choice<hal::PixelFormat>("format", cam.capture.format,
                             {{"yuv420", hal::PixelFormat::kYuv420},
                              {"rgb24", hal::PixelFormat::kRgb24},
                              {"bgr24", hal::PixelFormat::kBgr24}});
  s.boolean("rotate_180", cam.rotate_180);
  if (st && cam.backend == CameraBackend::kReplay && cam.replay_dir.empty()) {
    s.fail(path + ".replay_dir", "required when backend is \"replay\"");
  }
}

void parse_servo(const json& j, ServoSettings& sv, Status& st) {
  Section s(j, "servo", {"backend", "gpiod", "sysfs_pwm", "pca9685"}, st);
  s.choice<ServoBackend>("backend", sv.backend,
                         {{"sim", ServoBackend::kSim},
                          {"gpiod", ServoBackend::kGpiod},
                          {"sysfs_pwm", ServoBackend::kSysfsPwm},
                          {"pca9685", ServoBackend::kPca9685}});
  if (s.has("gpiod")) {
    Section g(s.at("gpiod"), "servo.gpiod", {"chip", "lines", "rt_priority"}, st);
    g.string("chip", sv.gpiod_chip, 255);
    g.integer("rt_priority", sv.gpiod_rt_priority, 1, 99);
    if (g.has("lines")) {
      const json& l = s.at("gpiod").at("lines");
      if (!l.is_array() || l.empty() || l.size() > 16) {
        g.fail("servo.gpiod.lines", "must be an array of 1..16 GPIO line numbers in [0, 511]");
      } else {
        sv.gpiod_lines.clear();
        for (std::size_t i = 0; i < l.size(); ++i) {
          if (!l[i].is_number_integer() || l[i].get<long long>() < 0 || l[i].get<long long>() > 511) {
            g.fail("servo.gpiod.lines[" + std::to_string(i) + "]",
                   "must be an integer in [0, 511], got " + l[i].dump());
            break;
          }
          sv.gpiod_lines.push_back(l[i].get<unsigned>());
        }
      }
    }
  }
  if (s.has("sysfs_pwm")) {
    Section p(s.at("sysfs_pwm"), "servo.sysfs_pwm", {"root", "channels"}, st);
    p.string("root", sv.sysfs_root);
    if (p.has("channels")) {
      const json& c = s.at("sysfs_pwm").at("channels");
      if (!c.is_array() || c.empty() || c.size() > 16) {
        p.fail("servo.sysfs_pwm.channels", "must be an array of 1..16 [chip, channel] pairs");
      } else {
        sv.sysfs_channels.clear();
        for (std::size_t i = 0; i < c.size(); ++i) {
          const json& e = c[i];
          const bool ok = e.is_array() && e.size() == 2 && e[0].is_number_integer() && e[1].is_number_integer() &&
                          e[0].get<long long>() >= 0 && e[0].get<long long>() <= 63 && e[1].get<long long>() >= 0 &&
                          e[1].get<long long>() <= 63;
          if (!ok) {
            p.fail("servo.sysfs_pwm.channels[" + std::to_string(i) + "]",
                   "must be [chip, channel] with both in [0, 63], got " + e.dump());
            break;
          }
          sv.sysfs_channels.push_back({e[0].get<unsigned>(), e[1].get<unsigned>()});
        }
      }
    }
  }
  if (s.has("pca9685")) {
    Section p(s.at("pca9685"), "servo.pca9685", {"bus", "address", "osc_hz", "pwm_hz", "channels"}, st);
    p.string("bus", sv.pca9685_bus, 255);
    p.integer("address", sv.pca9685_address, 0x03, 0x77);
    p.number("osc_hz", sv.pca9685_osc_hz, 20'000'000, 30'000'000);
    p.number("pwm_hz", sv.pca9685_pwm_hz, 24, 1526);
    p.integer("channels", sv.pca9685_channels, 1, 16);
  }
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
          {"camera_id", c.camera_id},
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
  Status st;
  Section root(j, "", {"loop", "servo", "cameras", "jpeg", "control"}, st);
  if (root.has("loop")) {
    Section l(j.at("loop"), "loop", {"rate_hz", "rt_priority", "lock_memory", "cpu", "histogram_max_us"}, st);
    l.number("rate_hz", cfg.loop.rate_hz, 1, 1000);
    l.integer("rt_priority", cfg.loop.rt_priority, 1, 99);
    l.boolean("lock_memory", cfg.loop.lock_memory);
    l.integer("cpu", cfg.loop.cpu, -1, 1023);
    l.integer("histogram_max_us", cfg.loop.histogram_max_us, 100, 1'000'000);
  }
  if (root.has("servo")) parse_servo(j.at("servo"), cfg.servo, st);
  if (root.has("cameras")) {
    Section c(j.at("cameras"), "cameras", {"effector", "shelf"}, st);
    if (c.has("effector")) parse_camera(j.at("cameras").at("effector"), "cameras.effector", cfg.effector_camera, st);
    if (c.has("shelf")) parse_camera(j.at("cameras").at("shelf"), "cameras.shelf", cfg.shelf_camera, st);
  }
  if (root.has("jpeg")) {
    Section q(j.at("jpeg"), "jpeg", {"quality"}, st);
    q.integer("quality", cfg.jpeg_quality, 1, 100);
  }
  if (!st) return st.error();
  if (j.contains("control")) {
    auto control = control::parse_control_config(j.at("control"));
    if (!control) {
      return make_error(control.error().code, "control." + control.error().message);
    }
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
