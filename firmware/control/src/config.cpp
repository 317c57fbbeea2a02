#include "grasp/control/config.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "grasp/session/json_reader.hpp"

namespace grasp::control {
namespace {

using nlohmann::json;
using session::format_number;
using session::JsonSection;
using session::show_json;

// A duration given in milliseconds, stored in microseconds.
void ms(JsonSection& s, std::string_view key, std::int64_t& out_us, double lo_ms, double hi_ms) {
  double v = static_cast<double>(out_us) / 1000.0;
  const bool present = s.has(key);
  s.number(key, lo_ms, hi_ms, v);
  if (present && s.ok()) out_us = static_cast<std::int64_t>(std::llround(v * 1000.0));
}

void sign(JsonSection& s, std::string_view key, int& out) {
  const json* v = s.get(key);
  if (v == nullptr) return;
  if (!v->is_number_integer() || (v->get<std::int64_t>() != 1 && v->get<std::int64_t>() != -1)) {
    s.fail(key, "must be -1 or +1, got " + show_json(*v));
    return;
  }
  out = v->get<int>();
}

// "must be in [lo, hi], got v" for a value already read (a default checked against limits read later).
void check_in(JsonSection& s, std::string_view key, double v, double lo, double hi) {
  if (s.ok() && (v < lo || v > hi)) {
    s.fail(key, "must be in [" + format_number(lo) + ", " + format_number(hi) + "], got " + format_number(v));
  }
}

void parse_controller(const JsonSection& root, ControllerConfig& c) {
  JsonSection o =
      root.section("controller", {"deadband", "alpha", "gain", "k_yaw_deg", "k_pitch_deg", "s_yaw", "s_pitch"});
  o.number("deadband", 0.0, 0.5, c.deadband)
      .number("alpha", 0.0, 0.99, c.alpha)
      .number("gain", 0.0, 100.0, c.gain)
      .number("k_yaw_deg", 0.0, 360.0, c.k_yaw_deg)
      .number("k_pitch_deg", 0.0, 360.0, c.k_pitch_deg);
  sign(o, "s_yaw", c.s_yaw);
  sign(o, "s_pitch", c.s_pitch);
}

void parse_selection(const JsonSection& root, SelectionConfig& c) {
  JsonSection o = root.section("selection", {"strategy", "seed", "lock"});
  o.choice<SelectionStrategy>("strategy", c.strategy,
                              {{"highest_logit", SelectionStrategy::kHighestLogit},
                               {"random", SelectionStrategy::kRandom},
                               {"first", SelectionStrategy::kFirst}})
      .integer("seed", 0, std::numeric_limits<std::uint64_t>::max(), c.seed);
  o.section("lock", {"enabled", "margin", "frames", "match_radius"})
      .boolean("enabled", c.lock_enabled)
      .number("margin", 0.0, 1.0, c.lock_margin)
      .integer("frames", 1, 1000, c.lock_frames)
      .number("match_radius", 0.001, 1.5, c.lock_match_radius);
}

void parse_search_stations(JsonSection& o, FsmConfig& c) {
  const json* st = o.array("search_stations", 0, kMaxSearchStations, "[x_m, y_m, z_m] gantry positions");
  if (st == nullptr) return;
  c.search_station_count = 0;
  constexpr double kAny = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < st->size(); ++i) {
    std::vector<double> v;
    if (!o.numbers_value((*st)[i], o.path("search_stations") + "[" + std::to_string(i) + "]", 3, 3, -kAny, kAny, v))
      return;
    c.search_stations[i] = GantryTarget{v[0], v[1], v[2]};
    c.search_station_count = static_cast<std::uint32_t>(i + 1);
  }
}

void parse_search(const JsonSection& fsm, FsmConfig& c) {
  JsonSection s = fsm.section(
      "search", {"yaw_min_deg", "yaw_max_deg", "period_ms", "pitch_deg", "gantry_x_m", "gantry_y_m", "gantry_z_m"});
  s.number("yaw_min_deg", -180.0, 180.0, c.search_yaw_min_deg)
      .number("yaw_max_deg", -180.0, 180.0, c.search_yaw_max_deg);
  ms(s, "period_ms", c.search_period_us, 100.0, 600000.0);
  s.number("pitch_deg", -180.0, 180.0, c.search_pitch_deg)
      .number("gantry_x_m", -10.0, 10.0, c.search_position.x_m)
      .number("gantry_y_m", -10.0, 10.0, c.search_position.y_m)
      .number("gantry_z_m", -10.0, 10.0, c.search_position.z_m);
  if (s.ok() && c.search_yaw_min_deg > c.search_yaw_max_deg)
    s.fail("yaw_max_deg", "must be >= " + s.path("yaw_min_deg") + " (" + format_number(c.search_yaw_min_deg) +
                              "), got " + format_number(c.search_yaw_max_deg));
}

void parse_approach(const JsonSection& fsm, FsmConfig& c) {
  JsonSection a = fsm.section("approach", {"axis", "step_per_frame", "lift_to", "floor_enabled", "floor_jaw_z_m",
                                           "jaw_reach_m", "orient_aspect"});
  a.choice<Joint>("axis", c.approach_axis,
                  {{"yaw_deg", Joint::kYaw},
                   {"pitch_deg", Joint::kPitch},
                   {"roll_deg", Joint::kRoll},
                   {"gantry_x_m", Joint::kGantryX},
                   {"gantry_y_m", Joint::kGantryY},
                   {"gantry_z_m", Joint::kGantryZ}})
      .number("step_per_frame", -1.0, 1.0, c.approach_step_per_frame);
  if (a.ok() && c.approach_step_per_frame == 0.0) a.fail("step_per_frame", "must be non-zero in [-1, 1], got 0");
  a.number("lift_to", -1000.0, 1000.0, c.lift_to)
      .boolean("floor_enabled", c.approach_floor_enabled)
      .number("floor_jaw_z_m", -10.0, 10.0, c.approach_floor_jaw_z_m)
      .number("jaw_reach_m", 0.0, 10.0, c.jaw_reach_m)
      .number("orient_aspect", 0.0, 100.0, c.orient_aspect);
  if (a.ok() && c.orient_aspect > 0.0 && c.orient_aspect < 1.0)
    a.fail("orient_aspect", "must be 0 (off) or >= 1, got " + format_number(c.orient_aspect));
  if (a.ok() && c.approach_floor_enabled && c.approach_axis != Joint::kGantryZ)
    a.fail("floor_enabled", "needs " + a.path("axis") + " gantry_z_m (the floor is a jaw height), got axis " +
                                std::string(joint_name(c.approach_axis)));
}

void parse_fsm(const JsonSection& root, FsmConfig& c) {
  JsonSection o = root.section("fsm", {"stale_after_ms",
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
  ms(o, "stale_after_ms", c.stale_after_us, 1.0, 60000.0);
  ms(o, "hold_timeout_ms", c.hold_timeout_us, 0.0, 600000.0);
  o.number("tau_similarity", 0.0, 1.0, c.tau_similarity)
      .integer("terminate_missed_frames", 1, 100000, c.terminate_missed_frames)
      .integer("lost_frames", 1, 100000, c.lost_frames)
      .integer("align_frames", 1, 1000, c.align_frames)
      .number("align_tolerance", 0.001, 0.5, c.align_tolerance)
      .boolean("open_loop", c.open_loop)
      .number("tau_close", 0.0001, 1.0, c.tau_close);
  ms(o, "grasp_ms", c.grasp_us, 0.0, 60000.0);
  ms(o, "release_ms", c.release_us, 0.0, 60000.0);
  ms(o, "settle_ms", c.settle_us, 0.0, 60000.0);
  o.boolean("safe_pose_keeps_claw", c.safe_pose_keeps_claw);
  ms(o, "station_timeout_ms", c.station_timeout_us, 0.0, 86400000.0);
  o.integer("verify_frames", 0, 1000, c.verify_frames)
      .number("verify_radius", 0.0, 1.5, c.verify_radius)
      .number("verify_area_ratio", 0.0, 100.0, c.verify_area_ratio)
      .integer("max_grasp_retries", 0, 1000, c.max_grasp_retries)
      .integer("max_object_attempts", 0, 1000, c.max_object_attempts)
      .number("object_match_m", 0.001, 1.0, c.object_match_m)
      .number("table_z_m", -10.0, 10.0, c.table_z_m)
      .number("camera_forward_m", -1.0, 1.0, c.camera_forward_m)
      .number("camera_up_m", -1.0, 1.0, c.camera_up_m)
      .number("camera_tilt_deg", -90.0, 90.0, c.camera_tilt_deg);
  ms(o, "object_timeout_ms", c.object_timeout_us, 0.0, 86400000.0);
  o.boolean("latency_compensation", c.latency_compensation)
      .boolean("grasp_when_exhausted", c.grasp_when_exhausted)
      .number("camera_hfov_deg", 1.0, 179.0, c.camera_hfov_deg)
      .number("camera_vfov_deg", 1.0, 179.0, c.camera_vfov_deg);
  parse_search_stations(o, c);
  parse_search(o, c);
  parse_approach(o, c);
}

constexpr std::array<std::string_view, kNumJoints> kJointKeys = {"yaw_deg",    "pitch_deg",  "roll_deg", "gantry_x_m",
                                                                 "gantry_y_m", "gantry_z_m", "claw"};

void parse_joints(const JsonSection& arm, ArmConfig& c) {
  const JsonSection joints = arm.section("joints", kJointKeys);
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    JointLimits& l = c.joints[i];
    JsonSection jo = joints.section(joint_name(static_cast<Joint>(i)), {"min", "max", "slew_per_tick", "home", "safe"});
    jo.number("min", -1000.0, 1000.0, l.min).number("max", -1000.0, 1000.0, l.max);
    jo.number("slew_per_tick", 1e-9, 1000.0, l.slew_per_tick);
    if (jo.ok() && l.min >= l.max)
      jo.fail("max", "must be > " + jo.path("min") + " (" + format_number(l.min) + "), got " + format_number(l.max));
    // home/safe are range-checked against this joint's own limits, given or defaulted.
    jo.number("home", l.min, l.max, l.home).number("safe", l.min, l.max, l.safe);
    check_in(jo, "home", l.home, l.min, l.max);
    check_in(jo, "safe", l.safe, l.min, l.max);
  }
}

void parse_actuators(JsonSection& arm, ArmConfig& c) {
  const json* acts = arm.array("actuators", 1, kMaxActuators, "actuators");
  if (acts == nullptr) return;
  c.actuator_count = static_cast<std::uint32_t>(acts->size());
  for (std::size_t i = 0; i < acts->size(); ++i) {
    ActuatorConfig a;
    JsonSection ao = arm.section_at((*acts)[i], arm.path("actuators") + "[" + std::to_string(i) + "]",
                                    {"name", "mix", "neutral_us", "us_per_unit", "pulse_min_us", "pulse_max_us"});
    ao.required("name").string("name", 4096, a.name, session::Empty::kRejected).required("mix");
    JsonSection mo = ao.section("mix", kJointKeys);
    for (std::size_t jn = 0; jn < kNumJoints; ++jn)
      mo.number(joint_name(static_cast<Joint>(jn)), -100.0, 100.0, a.mix[jn]);
    ao.number("neutral_us", 0.0, 20000.0, a.neutral_us)
        .number("us_per_unit", -100000.0, 100000.0, a.us_per_unit)
        .number("pulse_min_us", 0.0, 20000.0, a.pulse_min_us)
        .number("pulse_max_us", 0.0, 20000.0, a.pulse_max_us);
    if (ao.ok() && a.pulse_min_us >= a.pulse_max_us)
      ao.fail("pulse_max_us", "must be > " + ao.path("pulse_min_us") + " (" + format_number(a.pulse_min_us) +
                                  "), got " + format_number(a.pulse_max_us));
    c.actuators[i] = std::move(a);
  }
  for (std::size_t i = acts->size(); i < kMaxActuators; ++i) c.actuators[i] = ActuatorConfig{};
}

// Search stations and the lift target must be reachable by this arm (checked after both sections).
void check_reach(JsonSection& root, const ControlConfig& cfg) {
  const Joint js[3] = {Joint::kGantryX, Joint::kGantryY, Joint::kGantryZ};
  for (std::uint32_t i = 0; i < cfg.fsm.search_station_count && root.ok(); ++i) {
    const GantryTarget& st = cfg.fsm.search_stations[i];
    const double v[3] = {st.x_m, st.y_m, st.z_m};
    for (std::size_t k = 0; k < 3 && root.ok(); ++k) {
      const JointLimits& l = cfg.arm.joints[static_cast<std::size_t>(js[k])];
      if (v[k] < l.min || v[k] > l.max)
        root.fail_at("fsm.search_stations[" + std::to_string(i) + "][" + std::to_string(k) + "]",
                     "must be in [" + format_number(l.min) + ", " + format_number(l.max) + "] (arm.joints." +
                         std::string(joint_name(js[k])) + "), got " + format_number(v[k]));
    }
  }
  const JointLimits& a = cfg.arm.joints[static_cast<std::size_t>(cfg.fsm.approach_axis)];
  if (root.ok() && (cfg.fsm.lift_to < a.min || cfg.fsm.lift_to > a.max))
    root.fail_at("fsm.approach.lift_to", "must be in [" + format_number(a.min) + ", " + format_number(a.max) +
                                             "] (arm.joints." + std::string(joint_name(cfg.fsm.approach_axis)) +
                                             "), got " + format_number(cfg.fsm.lift_to));
}

json ms_json(std::int64_t us) {
  if (us % 1000 == 0) return json(us / 1000);
  return json(static_cast<double>(us) / 1000.0);
}

}  // namespace

Result<ControlConfig> parse_control_config(const nlohmann::json& j) {
  ControlConfig cfg;
  JsonSection root(j, "", {"controller", "selection", "fsm", "arm"});
  parse_controller(root, cfg.controller);
  parse_selection(root, cfg.selection);
  parse_fsm(root, cfg.fsm);
  JsonSection arm = root.section("arm", {"joints", "actuators"});
  parse_joints(arm, cfg.arm);
  parse_actuators(arm, cfg.arm);
  check_reach(root, cfg);
  if (auto st = root.status(); !st) return st.error();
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
