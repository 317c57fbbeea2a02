#include "grasp/control/config.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace grasp::control {
namespace {

using nlohmann::json;

std::string fmt_num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string show(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

std::string join_path(const std::string& prefix, std::string_view key) {
  return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
}

// Walks one JSON object: rejects unknown keys, reads typed, range-checked values.
// The first error wins; later reads are no-ops so call sites stay linear.
class Obj {
 public:
  Obj(const json* j, std::string path, std::optional<Error>& err, std::initializer_list<std::string_view> allowed)
      : j_(j), path_(std::move(path)), err_(err) {
    if (err_ || j_ == nullptr) return;
    if (!j_->is_object()) {
      fail(path_.empty() ? std::string("control config") : path_, "must be an object, got " + show(*j_));
      return;
    }
    for (const auto& [key, value] : j_->items()) {
      bool known = false;
      for (auto a : allowed) known = known || a == key;
      if (!known) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(join_path(path_, key), "unknown key (allowed: " + list + ")");
        return;
      }
    }
  }

  [[nodiscard]] const json* get(std::string_view key) const {
    if (err_ || j_ == nullptr || !j_->is_object()) return nullptr;
    auto it = j_->find(key);
    return it == j_->end() ? nullptr : &*it;
  }
  [[nodiscard]] std::string path(std::string_view key) const { return join_path(path_, key); }

  void fail(const std::string& path, const std::string& what) {
    if (!err_) err_ = make_error(ErrorCode::kInvalidArgument, path + ": " + what);
  }

  void num(std::string_view key, double& out, double lo, double hi) {
    const json* v = get(key);
    if (v == nullptr) return;
    if (!v->is_number()) return fail(path(key), "must be a number, got " + show(*v));
    const double d = v->get<double>();
    if (!std::isfinite(d) || d < lo || d > hi)
      return fail(path(key), "must be in [" + fmt_num(lo) + ", " + fmt_num(hi) + "], got " + fmt_num(d));
    out = d;
  }

  void integer(std::string_view key, int& out, int lo, int hi) {
    const json* v = get(key);
    if (v == nullptr) return;
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v->is_number()) return fail(path(key), "must be an integer in " + range + ", got " + show(*v));
    const double d = v->get<double>();
    if (!v->is_number_integer() || d < lo || d > hi)
      return fail(path(key), "must be an integer in " + range + ", got " + show(*v));
    out = v->get<int>();
  }

  void u64(std::string_view key, std::uint64_t& out) {
    const json* v = get(key);
    if (v == nullptr) return;
    if (!v->is_number_unsigned() && !(v->is_number_integer() && v->get<std::int64_t>() >= 0))
      return fail(path(key), "must be an integer in [0, 18446744073709551615], got " + show(*v));
    out = v->get<std::uint64_t>();
  }

  void boolean(std::string_view key, bool& out) {
    const json* v = get(key);
    if (v == nullptr) return;
    if (!v->is_boolean()) return fail(path(key), "must be true or false, got " + show(*v));
    out = v->get<bool>();
  }

  // A duration given in milliseconds, stored in microseconds.
  void ms(std::string_view key, std::int64_t& out_us, double lo_ms, double hi_ms) {
    double v = static_cast<double>(out_us) / 1000.0;
    const bool present = get(key) != nullptr;
    num(key, v, lo_ms, hi_ms);
    if (present && !err_) out_us = static_cast<std::int64_t>(std::llround(v * 1000.0));
  }

  void sign(std::string_view key, int& out) {
    const json* v = get(key);
    if (v == nullptr) return;
    if (!v->is_number_integer() || (v->get<std::int64_t>() != 1 && v->get<std::int64_t>() != -1))
      return fail(path(key), "must be -1 or +1, got " + show(*v));
    out = v->get<int>();
  }

 private:
  const json* j_;
  std::string path_;
  std::optional<Error>& err_;
};

void parse_controller(const json* j, ControllerConfig& c, std::optional<Error>& err) {
  Obj o(j, "controller", err, {"deadband", "alpha", "gain", "k_yaw_deg", "k_pitch_deg", "s_yaw", "s_pitch"});
  o.num("deadband", c.deadband, 0.0, 0.5);
  o.num("alpha", c.alpha, 0.0, 0.99);
  o.num("gain", c.gain, 0.0, 100.0);
  o.num("k_yaw_deg", c.k_yaw_deg, 0.0, 360.0);
  o.num("k_pitch_deg", c.k_pitch_deg, 0.0, 360.0);
  o.sign("s_yaw", c.s_yaw);
  o.sign("s_pitch", c.s_pitch);
}

void parse_selection(const json* j, SelectionConfig& c, std::optional<Error>& err) {
  Obj o(j, "selection", err, {"strategy", "seed", "lock"});
  if (const json* s = o.get("strategy")) {
    if (!s->is_string() || !parse_selection_strategy(s->get<std::string>(), c.strategy))
      o.fail(o.path("strategy"), "must be one of highest_logit, random, first, got " + show(*s));
  }
  o.u64("seed", c.seed);
  Obj l(o.get("lock"), "selection.lock", err, {"enabled", "margin", "frames", "match_radius"});
  l.boolean("enabled", c.lock_enabled);
  l.num("margin", c.lock_margin, 0.0, 1.0);
  l.integer("frames", c.lock_frames, 1, 1000);
  l.num("match_radius", c.lock_match_radius, 0.001, 1.5);
}

void parse_fsm(const json* j, FsmConfig& c, std::optional<Error>& err) {
  Obj o(j, "fsm", err,
        {"stale_after_ms",
         "hold_timeout_ms",
         "tau_similarity",
         "terminate_missed_frames",
         "lost_frames",
         "align_frames",
         "align_tolerance",
         "open_loop",
         "tau_close",
         "grasp_ms",
         "release_ms",
         "settle_ms",
         "safe_pose_keeps_claw",
         "search",
         "search_stations",
         "station_timeout_ms",
         "verify_frames",
         "verify_radius",
         "verify_area_ratio",
         "max_grasp_retries",
         "max_object_attempts",
         "object_match_m",
         "object_timeout_ms",
         "table_z_m",
         "camera_forward_m",
         "camera_up_m",
         "camera_tilt_deg",
         "latency_compensation",
         "grasp_when_exhausted",
         "camera_hfov_deg",
         "camera_vfov_deg",
         "approach"});
  o.ms("stale_after_ms", c.stale_after_us, 1.0, 60000.0);
  o.ms("hold_timeout_ms", c.hold_timeout_us, 0.0, 600000.0);
  o.num("tau_similarity", c.tau_similarity, 0.0, 1.0);
  o.integer("terminate_missed_frames", c.terminate_missed_frames, 1, 100000);
  o.integer("lost_frames", c.lost_frames, 1, 100000);
  o.integer("align_frames", c.align_frames, 1, 1000);
  o.num("align_tolerance", c.align_tolerance, 0.001, 0.5);
  o.boolean("open_loop", c.open_loop);
  o.num("tau_close", c.tau_close, 0.0001, 1.0);
  o.ms("grasp_ms", c.grasp_us, 0.0, 60000.0);
  o.ms("release_ms", c.release_us, 0.0, 60000.0);
  o.ms("settle_ms", c.settle_us, 0.0, 60000.0);
  o.boolean("safe_pose_keeps_claw", c.safe_pose_keeps_claw);
  o.ms("station_timeout_ms", c.station_timeout_us, 0.0, 86400000.0);
  o.integer("verify_frames", c.verify_frames, 0, 1000);
  o.num("verify_radius", c.verify_radius, 0.0, 1.5);
  o.num("verify_area_ratio", c.verify_area_ratio, 0.0, 100.0);
  o.integer("max_grasp_retries", c.max_grasp_retries, 0, 1000);
  o.integer("max_object_attempts", c.max_object_attempts, 0, 1000);
  o.num("object_match_m", c.object_match_m, 0.001, 1.0);
  o.num("table_z_m", c.table_z_m, -10.0, 10.0);
  o.num("camera_forward_m", c.camera_forward_m, -1.0, 1.0);
  o.num("camera_up_m", c.camera_up_m, -1.0, 1.0);
  o.num("camera_tilt_deg", c.camera_tilt_deg, -90.0, 90.0);
  o.ms("object_timeout_ms", c.object_timeout_us, 0.0, 86400000.0);
  o.boolean("latency_compensation", c.latency_compensation);
  o.boolean("grasp_when_exhausted", c.grasp_when_exhausted);
  o.num("camera_hfov_deg", c.camera_hfov_deg, 1.0, 179.0);
  o.num("camera_vfov_deg", c.camera_vfov_deg, 1.0, 179.0);
  if (const json* st = o.get("search_stations")) {
    const std::string p = "fsm.search_stations";
    if (!st->is_array() || st->size() > kMaxSearchStations) {
      o.fail(p, "must be an array of at most " + std::to_string(kMaxSearchStations) +
                    " [x_m, y_m, z_m] gantry positions, got " + show(*st));
    } else {
      c.search_station_count = 0;
      for (std::size_t i = 0; i < st->size() && !err; ++i) {
        const json& e = (*st)[i];
        const std::string pi = p + "[" + std::to_string(i) + "]";
        if (!e.is_array() || e.size() != 3) {
          o.fail(pi, "must be [x_m, y_m, z_m], got " + show(e));
          break;
        }
        double v[3] = {0.0, 0.0, 0.0};
        for (std::size_t k = 0; k < 3; ++k) {
          if (!e[k].is_number() || !std::isfinite(e[k].get<double>())) {
            o.fail(pi + "[" + std::to_string(k) + "]", "must be a number, got " + show(e[k]));
            break;
          }
          v[k] = e[k].get<double>();
        }
        if (err) break;
        c.search_stations[i] = GantryTarget{v[0], v[1], v[2]};
        c.search_station_count = static_cast<std::uint32_t>(i + 1);
      }
    }
  }

  Obj s(o.get("search"), "fsm.search", err,
        {"yaw_min_deg", "yaw_max_deg", "period_ms", "pitch_deg", "gantry_x_m", "gantry_y_m", "gantry_z_m"});
  s.num("yaw_min_deg", c.search_yaw_min_deg, -180.0, 180.0);
  s.num("yaw_max_deg", c.search_yaw_max_deg, -180.0, 180.0);
  s.ms("period_ms", c.search_period_us, 100.0, 600000.0);
  s.num("pitch_deg", c.search_pitch_deg, -180.0, 180.0);
  s.num("gantry_x_m", c.search_position.x_m, -10.0, 10.0);
  s.num("gantry_y_m", c.search_position.y_m, -10.0, 10.0);
  s.num("gantry_z_m", c.search_position.z_m, -10.0, 10.0);
  if (!err && c.search_yaw_min_deg > c.search_yaw_max_deg)
    s.fail("fsm.search.yaw_max_deg", "must be >= fsm.search.yaw_min_deg (" + fmt_num(c.search_yaw_min_deg) + "), got " +
                                         fmt_num(c.search_yaw_max_deg));

  Obj a(o.get("approach"), "fsm.approach", err,
        {"axis", "step_per_frame", "lift_to", "floor_enabled", "floor_jaw_z_m", "jaw_reach_m", "orient_aspect"});
  if (const json* ax = a.get("axis")) {
    if (!ax->is_string() || !parse_joint_name(ax->get<std::string>(), c.approach_axis))
      a.fail(a.path("axis"),
             "must be one of yaw_deg, pitch_deg, roll_deg, gantry_x_m, gantry_y_m, gantry_z_m, got " + show(*ax));
    else if (c.approach_axis == Joint::kClaw)
      a.fail(a.path("axis"), "must be a motion joint, not the claw");
  }
  a.num("step_per_frame", c.approach_step_per_frame, -1.0, 1.0);
  if (!err && c.approach_step_per_frame == 0.0) a.fail(a.path("step_per_frame"), "must be non-zero in [-1, 1], got 0");
  a.num("lift_to", c.lift_to, -1000.0, 1000.0);
  a.boolean("floor_enabled", c.approach_floor_enabled);
  a.num("floor_jaw_z_m", c.approach_floor_jaw_z_m, -10.0, 10.0);
  a.num("jaw_reach_m", c.jaw_reach_m, 0.0, 10.0);
  a.num("orient_aspect", c.orient_aspect, 0.0, 100.0);
  if (!err && c.orient_aspect > 0.0 && c.orient_aspect < 1.0)
    a.fail(a.path("orient_aspect"), "must be 0 (off) or >= 1, got " + fmt_num(c.orient_aspect));
  if (!err && c.approach_floor_enabled && c.approach_axis != Joint::kGantryZ)
    a.fail(a.path("floor_enabled"), "needs fsm.approach.axis gantry_z_m (the floor is a jaw height), got axis " +
                                        std::string(joint_name(c.approach_axis)));
}

void parse_arm(const json* j, ArmConfig& c, std::optional<Error>& err) {
  Obj o(j, "arm", err, {"joints", "actuators"});
  Obj joints(o.get("joints"), "arm.joints", err,
             {"yaw_deg", "pitch_deg", "roll_deg", "gantry_x_m", "gantry_y_m", "gantry_z_m", "claw"});
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const auto name = joint_name(static_cast<Joint>(i));
    const std::string p = "arm.joints." + std::string(name);
    JointLimits& l = c.joints[i];
    Obj jo(joints.get(name), p, err, {"min", "max", "slew_per_tick", "home", "safe"});
    jo.num("min", l.min, -1000.0, 1000.0);
    jo.num("max", l.max, -1000.0, 1000.0);
    jo.num("slew_per_tick", l.slew_per_tick, 1e-9, 1000.0);
    if (!err && l.min >= l.max)
      jo.fail(p + ".max", "must be > " + p + ".min (" + fmt_num(l.min) + "), got " + fmt_num(l.max));
    // home/safe are range-checked against this joint's own limits.
    jo.num("home", l.home, l.min, l.max);
    jo.num("safe", l.safe, l.min, l.max);
    if (!err && (l.home < l.min || l.home > l.max))
      jo.fail(p + ".home", "must be in [" + fmt_num(l.min) + ", " + fmt_num(l.max) + "], got " + fmt_num(l.home));
    if (!err && (l.safe < l.min || l.safe > l.max))
      jo.fail(p + ".safe", "must be in [" + fmt_num(l.min) + ", " + fmt_num(l.max) + "], got " + fmt_num(l.safe));
  }

  const json* acts = o.get("actuators");
  if (acts == nullptr || err) return;
  if (!acts->is_array() || acts->empty() || acts->size() > kMaxActuators) {
    o.fail("arm.actuators",
           "must be an array of 1 to " + std::to_string(kMaxActuators) + " actuators, got " + show(*acts));
    return;
  }
  c.actuator_count = static_cast<std::uint32_t>(acts->size());
  for (std::size_t i = 0; i < acts->size(); ++i) {
    const std::string p = "arm.actuators[" + std::to_string(i) + "]";
    ActuatorConfig a;
    Obj ao(&(*acts)[i], p, err, {"name", "mix", "neutral_us", "us_per_unit", "pulse_min_us", "pulse_max_us"});
    const json* name = ao.get("name");
    if (!err && (name == nullptr || !name->is_string() || name->get<std::string>().empty())) {
      ao.fail(p + ".name", "must be a non-empty string" + (name ? ", got " + show(*name) : std::string(" (required)")));
    } else if (name != nullptr) {
      a.name = name->get<std::string>();
    }
    const json* mix = ao.get("mix");
    if (!err && mix == nullptr) ao.fail(p + ".mix", "required: an object of joint name -> weight");
    Obj mo(mix, p + ".mix", err,
           {"yaw_deg", "pitch_deg", "roll_deg", "gantry_x_m", "gantry_y_m", "gantry_z_m", "claw"});
    for (std::size_t jn = 0; jn < kNumJoints; ++jn)
      mo.num(joint_name(static_cast<Joint>(jn)), a.mix[jn], -100.0, 100.0);
    ao.num("neutral_us", a.neutral_us, 0.0, 20000.0);
    ao.num("us_per_unit", a.us_per_unit, -100000.0, 100000.0);
    ao.num("pulse_min_us", a.pulse_min_us, 0.0, 20000.0);
    ao.num("pulse_max_us", a.pulse_max_us, 0.0, 20000.0);
    if (!err && a.pulse_min_us >= a.pulse_max_us)
      ao.fail(p + ".pulse_max_us",
              "must be > " + p + ".pulse_min_us (" + fmt_num(a.pulse_min_us) + "), got " + fmt_num(a.pulse_max_us));
    c.actuators[i] = std::move(a);
  }
  for (std::size_t i = acts->size(); i < kMaxActuators; ++i) c.actuators[i] = ActuatorConfig{};
}

json ms_json(std::int64_t us) {
  if (us % 1000 == 0) return json(us / 1000);
  return json(static_cast<double>(us) / 1000.0);
}

}  // namespace

Result<ControlConfig> parse_control_config(const nlohmann::json& j) {
  ControlConfig cfg;
  std::optional<Error> err;
  Obj root(&j, "", err, {"controller", "selection", "fsm", "arm"});
  parse_controller(root.get("controller"), cfg.controller, err);
  parse_selection(root.get("selection"), cfg.selection, err);
  parse_fsm(root.get("fsm"), cfg.fsm, err);
  parse_arm(root.get("arm"), cfg.arm, err);
  // Search stations must be reachable by this arm's gantry (checked after both sections).
  for (std::uint32_t i = 0; i < cfg.fsm.search_station_count && !err; ++i) {
    const GantryTarget& st = cfg.fsm.search_stations[i];
    const double v[3] = {st.x_m, st.y_m, st.z_m};
    const Joint js[3] = {Joint::kGantryX, Joint::kGantryY, Joint::kGantryZ};
    for (std::size_t k = 0; k < 3 && !err; ++k) {
      const JointLimits& l = cfg.arm.joints[static_cast<std::size_t>(js[k])];
      if (v[k] < l.min || v[k] > l.max)
        err = make_error(ErrorCode::kInvalidArgument, "fsm.search_stations[" + std::to_string(i) + "][" +
                                                          std::to_string(k) + "]: must be in [" + fmt_num(l.min) +
                                                          ", " + fmt_num(l.max) + "] (arm.joints." +
                                                          std::string(joint_name(js[k])) + "), got " + fmt_num(v[k]));
    }
  }
  if (!err) {
    const JointLimits& a = cfg.arm.joints[static_cast<std::size_t>(cfg.fsm.approach_axis)];
    if (cfg.fsm.lift_to < a.min || cfg.fsm.lift_to > a.max)
      err =
          make_error(ErrorCode::kInvalidArgument,
                     "fsm.approach.lift_to: must be in [" + fmt_num(a.min) + ", " + fmt_num(a.max) + "] (arm.joints." +
                         std::string(joint_name(cfg.fsm.approach_axis)) + "), got " + fmt_num(cfg.fsm.lift_to));
  }
  if (err) return *err;
  return cfg;
}

nlohmann::json to_json(const ControlConfig& cfg) {
  json j;
  const auto& c = cfg.controller;
  j["controller"] = {
      {"deadband", c.deadband},       {"alpha", c.alpha}, {"gain", c.gain},      {"k_yaw_deg", c.k_yaw_deg},
      {"k_pitch_deg", c.k_pitch_deg}, {"s_yaw", c.s_yaw}, {"s_pitch", c.s_pitch}};
  const auto& s = cfg.selection;
  j["selection"] = {{"strategy", std::string(to_string(s.strategy))},
                    {"seed", s.seed},
                    {"lock",
                     {{"enabled", s.lock_enabled},
                      {"margin", s.lock_margin},
                      {"frames", s.lock_frames},
                      {"match_radius", s.lock_match_radius}}}};
  const auto& f = cfg.fsm;
  json stations = json::array();
  for (std::uint32_t i = 0; i < f.search_station_count && i < kMaxSearchStations; ++i)
    stations.push_back({f.search_stations[i].x_m, f.search_stations[i].y_m, f.search_stations[i].z_m});
  j["fsm"] = {{"stale_after_ms", ms_json(f.stale_after_us)},
              {"hold_timeout_ms", ms_json(f.hold_timeout_us)},
              {"tau_similarity", f.tau_similarity},
              {"terminate_missed_frames", f.terminate_missed_frames},
              {"lost_frames", f.lost_frames},
              {"align_frames", f.align_frames},
              {"align_tolerance", f.align_tolerance},
              {"open_loop", f.open_loop},
              {"tau_close", f.tau_close},
              {"grasp_ms", ms_json(f.grasp_us)},
              {"release_ms", ms_json(f.release_us)},
              {"settle_ms", ms_json(f.settle_us)},
              {"safe_pose_keeps_claw", f.safe_pose_keeps_claw},
              {"search_stations", stations},
              {"station_timeout_ms", ms_json(f.station_timeout_us)},
              {"verify_frames", f.verify_frames},
              {"verify_radius", f.verify_radius},
              {"verify_area_ratio", f.verify_area_ratio},
              {"max_grasp_retries", f.max_grasp_retries},
              {"max_object_attempts", f.max_object_attempts},
              {"object_match_m", f.object_match_m},
              {"table_z_m", f.table_z_m},
              {"camera_forward_m", f.camera_forward_m},
              {"camera_up_m", f.camera_up_m},
              {"camera_tilt_deg", f.camera_tilt_deg},
              {"object_timeout_ms", ms_json(f.object_timeout_us)},
              {"latency_compensation", f.latency_compensation},
              {"grasp_when_exhausted", f.grasp_when_exhausted},
              {"camera_hfov_deg", f.camera_hfov_deg},
              {"camera_vfov_deg", f.camera_vfov_deg},
              {"search",
               {{"yaw_min_deg", f.search_yaw_min_deg},
                {"yaw_max_deg", f.search_yaw_max_deg},
                {"period_ms", ms_json(f.search_period_us)},
                {"pitch_deg", f.search_pitch_deg},
                {"gantry_x_m", f.search_position.x_m},
                {"gantry_y_m", f.search_position.y_m},
                {"gantry_z_m", f.search_position.z_m}}},
              {"approach",
               {{"axis", std::string(joint_name(f.approach_axis))},
                {"step_per_frame", f.approach_step_per_frame},
                {"lift_to", f.lift_to},
                {"floor_enabled", f.approach_floor_enabled},
                {"floor_jaw_z_m", f.approach_floor_jaw_z_m},
                {"jaw_reach_m", f.jaw_reach_m},
                {"orient_aspect", f.orient_aspect}}}};
  json joints = json::object();
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const JointLimits& l = cfg.arm.joints[i];
    joints[std::string(joint_name(static_cast<Joint>(i)))] = {
        {"min", l.min}, {"max", l.max}, {"slew_per_tick", l.slew_per_tick}, {"home", l.home}, {"safe", l.safe}};
  }
  json acts = json::array();
  for (std::uint32_t i = 0; i < cfg.arm.actuator_count && i < kMaxActuators; ++i) {
    const ActuatorConfig& a = cfg.arm.actuators[i];
    json mix = json::object();
    for (std::size_t jn = 0; jn < kNumJoints; ++jn)
      if (a.mix[jn] != 0.0) mix[std::string(joint_name(static_cast<Joint>(jn)))] = a.mix[jn];
    acts.push_back({{"name", a.name},
                    {"mix", mix},
                    {"neutral_us", a.neutral_us},
                    {"us_per_unit", a.us_per_unit},
                    {"pulse_min_us", a.pulse_min_us},
                    {"pulse_max_us", a.pulse_max_us}});
  }
  j["arm"] = {{"joints", joints}, {"actuators", acts}};
  return j;
}

}  // namespace grasp::control
