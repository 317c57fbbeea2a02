#include "grasp/experiments/sim_config.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::experiments {
namespace {

using control::idx;
using control::Joint;

control::ActuatorConfig actuator_from(const sim::ChannelSpec& ch, const Eigen::Matrix2d& wrist_mix) {
  control::ActuatorConfig a;
  a.name = ch.actuator.name;
  a.mix.fill(0.0);
  switch (ch.role) {
    case sim::Role::kYaw:
      a.mix[idx(Joint::kYaw)] = 1.0;
      break;
    case sim::Role::kWristA:
      a.mix[idx(Joint::kPitch)] = wrist_mix(0, 0);
      a.mix[idx(Joint::kRoll)] = wrist_mix(0, 1);
      break;
    case sim::Role::kWristB:
      a.mix[idx(Joint::kPitch)] = wrist_mix(1, 0);
      a.mix[idx(Joint::kRoll)] = wrist_mix(1, 1);
      break;
    case sim::Role::kGantryX:
      a.mix[idx(Joint::kGantryX)] = 1.0;
      break;
    case sim::Role::kGantryY:
      a.mix[idx(Joint::kGantryY)] = 1.0;
      break;
    case sim::Role::kGantryZ:
      a.mix[idx(Joint::kGantryZ)] = 1.0;
      break;
    case sim::Role::kClaw:
      a.mix[idx(Joint::kClaw)] = 1.0;
      break;
  }
  // Same map both ways: the sim servo reads value = (pulse - neutral) / us_per_unit.
  a.neutral_us = ch.actuator.neutral_us;
  a.us_per_unit = ch.actuator.us_per_unit;
  a.pulse_min_us = ch.actuator.pulse_min_us;
  a.pulse_max_us = ch.actuator.pulse_max_us;
  return a;
}

const sim::ActuatorSpec* spec_of(const sim::SimArmConfig& arm, sim::Role role) {
  for (const auto& ch : arm.channels) {
    if (ch.role == role) return &ch.actuator;
  }
  return nullptr;
}

}  // namespace

sim::JointState search_start_pose() {
  sim::JointState q;
  q.gantry_x_m = 0.30;
  q.gantry_y_m = 0.10;
  q.gantry_z_m = 0.30;
  q.pitch_deg = 55.0;
  q.yaw_deg = 0.0;
  q.claw = 0.0;
  return q;
}

std::vector<control::GantryTarget> sort_search_stations() {
  const sim::JointState q = search_start_pose();
  return {{q.gantry_x_m, q.gantry_y_m, q.gantry_z_m},
          {0.16, 0.10, q.gantry_z_m},
          {0.44, 0.10, q.gantry_z_m},
          {0.22, 0.20, q.gantry_z_m},
          {0.38, 0.20, q.gantry_z_m}};
}

sim::WorldConfig experiment_world_config() {
  sim::WorldConfig w;
  w.table_colour = {150, 152, 150};
  w.table_texture = sim::Texture::kPlain;
  return w;
}

namespace {

// Actuators from the sim arm's channels, and each joint's limits, slew and home (the search pose).
void set_arm_limits(const sim::SimArmConfig& arm, double loop_s, control::ControlConfig& c) {
  c.arm.actuator_count = static_cast<std::uint32_t>(std::min<std::size_t>(arm.channels.size(), control::kMaxActuators));
  for (std::uint32_t i = 0; i < c.arm.actuator_count; ++i)
    c.arm.actuators[i] = actuator_from(arm.channels[i], arm.wrist_mix);

  const sim::JointState start = search_start_pose();
  auto set_joint = [&](Joint j, double lo, double hi, double slew, double home) {
    auto& l = c.arm.joints[static_cast<std::size_t>(idx(j))];
    l.min = lo;
    l.max = hi;
    l.slew_per_tick = slew;
    l.home = std::clamp(home, lo, hi);
    l.safe = l.home;
  };
  // Servo joints: a slew limit below the servos' ~300 deg/s so the command never outruns them.
  set_joint(Joint::kYaw, -90.0, 90.0, 150.0 * loop_s, start.yaw_deg);
  // Pitch: the wrist servos are +-90 deg and a = pitch + roll; with roll held at 0 pitch may use
  // the whole range, but looking up past 30 deg only sees the wall.
  set_joint(Joint::kPitch, -30.0, 85.0, 150.0 * loop_s, start.pitch_deg);
  set_joint(Joint::kRoll, -45.0, 45.0, 150.0 * loop_s, start.roll_deg);
  auto gantry = [&](Joint j, sim::Role r, double home) {
    const sim::ActuatorSpec* s = spec_of(arm, r);
    const double lo = s ? s->value_min : 0.0;
    const double hi = s ? s->value_max : 0.5;
    const double speed = s ? s->max_speed : 0.1;
    set_joint(j, lo, hi, 0.8 * speed * loop_s, home);
  };
  gantry(Joint::kGantryX, sim::Role::kGantryX, start.gantry_x_m);
  gantry(Joint::kGantryY, sim::Role::kGantryY, start.gantry_y_m);
  gantry(Joint::kGantryZ, sim::Role::kGantryZ, start.gantry_z_m);
  set_joint(Joint::kClaw, 0.0, 1.0, 1.5 * loop_s, 0.0);
}

void set_controller(control::ControlConfig& c) {
  // Controller: the sim camera's axes (sim arm.hpp) need s_yaw = -1 (a box right of centre
  // needs negative yaw) and s_pitch = +1 (a box below centre needs more pitch down). Gains: a
  // box at the frame edge (e = 0.5) is 31 deg off axis horizontally, so k = 40 deg per unit
  // error corrects ~2/3 of it per frame -- under-corrected on purpose, because the next box is
  // measured on a frame captured before this correction took effect (latency).
  c.controller.s_yaw = -1;
  c.controller.s_pitch = 1;
  c.controller.k_yaw_deg = 40.0;
  c.controller.k_pitch_deg = 30.0;
  c.controller.gain = 1.0;
  c.controller.alpha = 0.5;
  c.controller.deadband = 0.03;
}

void set_fsm_search(const sim::JointState& start, control::ControlConfig& c) {
  // FSM geometry. Search from above the near half of the table, looking down and ahead, so a
  // z-approach (descend while keeping the box centred) brings the jaws onto anything within
  // reach (the jaws are wrist_to_jaw_m ahead of the pivot).
  c.fsm.search_position = {start.gantry_x_m, start.gantry_y_m, start.gantry_z_m};
  // The claw reaches ~16 cm from the pivot, so one search position covers about a third of the
  // table: the FSM visits these stations (the first is the search pose) and ends the task only
  // when every one of them came up empty in a row.
  const std::vector<control::GantryTarget> stations = sort_search_stations();
  c.fsm.search_station_count = static_cast<std::uint32_t>(std::min(stations.size(), control::kMaxSearchStations));
  for (std::uint32_t i = 0; i < c.fsm.search_station_count; ++i) c.fsm.search_stations[i] = stations[i];
  c.fsm.search_pitch_deg = start.pitch_deg;
  c.fsm.search_yaw_min_deg = -50.0;
  c.fsm.search_yaw_max_deg = 50.0;
  c.fsm.approach_axis = Joint::kGantryZ;
  c.fsm.approach_step_per_frame = -0.012;
  c.fsm.lift_to = 0.30;
  c.fsm.tau_close = 0.45;
  c.fsm.align_frames = 1;
  // Centred within the deadband's width; a separate value so the no-deadband ablation (δ = 0)
  // can still finish ALIGN under sensor noise and box jitter.
  c.fsm.align_tolerance = 0.03;
  c.fsm.grasp_us = 900'000;
  c.fsm.release_us = 700'000;
  c.fsm.settle_us = 200'000;
}

// Timeouts from the latency profile's detection cycle; returns the cycle in ms for the other steps.
double set_fsm_timing(const LatencyConfig& latency, control::ControlConfig& c) {
  // Detection timing. A reply describes a frame ~RTT old and the next one comes ~inference
  // later, so the age seen by the loop peaks near RTT + inference: stale only beyond 2x that.
  const double infer_ms = latency.measured_inference ? 30.0 : latency.inference_ms;
  const double cycle_ms =
      latency.uplink_ms + latency.downlink_ms + infer_ms + 1000.0 / std::max(1.0, latency.camera_fps);
  c.fsm.stale_after_us = static_cast<std::int64_t>(std::max(1000.0, 2.5 * cycle_ms) * 1000.0);
  c.fsm.hold_timeout_us = c.fsm.stale_after_us + 3'000'000;
  // The sweep must be slow enough that a detection still points at something in view when it
  // arrives: a full sweep lasts at least 12 detection cycles.
  c.fsm.search_period_us = static_cast<std::int64_t>(std::max(8000.0, 12.0 * cycle_ms) * 1000.0);
  // "No object of interest for N frames": N frames must span more than a full sweep, or the
  // task would end before the scan has looked everywhere.
  c.fsm.terminate_missed_frames =
      static_cast<int>(std::ceil(1.5 * static_cast<double>(c.fsm.search_period_us) / 1000.0 / cycle_ms));
  c.fsm.lost_frames = std::max(3, static_cast<int>(std::ceil(1500.0 / cycle_ms)));
  // A station where something is seen but nothing gets delivered is given up after ~50 detection
  // cycles (~3 min at paper latency; the old app-layer station switch used 240 s).
  c.fsm.station_timeout_us = static_cast<std::int64_t>(std::max(30000.0, 50.0 * cycle_ms) * 1000.0);
  return cycle_ms;
}

void set_fsm_grasp_and_memory(const sim::SimArmConfig& arm, double cycle_ms, control::ControlConfig& c) {
  // The sim's claw cannot report holding: check with the camera after LIFT (two frames). A held
  // object keeps its GRASP-time size (0.9-1.1x in the sim runs); one left on the table is seen
  // from 10+ cm higher and shrinks to ~0.3-0.6x. Its centre moves up to ~0.2 either way, because
  // the GRASP-time box is one detection cycle old.
  c.fsm.verify_frames = 2;
  c.fsm.verify_area_ratio = 0.75;
  c.fsm.verify_radius = 0.25;
  c.fsm.max_grasp_retries = 2;
  // A z-approach that bottoms out before the box is "close" has a target out of this station's
  // reach (the claw reaches ~16 cm from the pivot): move on instead of closing on nothing.
  c.fsm.grasp_when_exhausted = false;
  // Object memory: four attempts at one object (by where it lies) without a delivery and it is
  // ignored, so a sort with an object the claw cannot hold still ends (DONE). An object not
  // grasped within ~60 detection cycles (at least 20 s) of being acquired is given up from that
  // station: a delivery takes 10-40 cycles (ALIGN, a ~20-frame descent, GRASP).
  c.fsm.max_object_attempts = 4;
  // Where objects lie on the table needs the camera on the claw (the sim's OpenCV-axes offset is
  // behind the jaw midpoint along the approach axis: -y is back).
  const sim::ArmGeometry& geo = arm.geometry;
  c.fsm.camera_forward_m = geo.wrist_to_jaw_m + geo.camera_offset_m.y();
  c.fsm.camera_up_m = geo.camera_offset_m.z();
  c.fsm.camera_tilt_deg = geo.camera_tilt_deg;
  c.fsm.camera_hfov_deg = geo.camera_hfov_deg;
  c.fsm.table_z_m = 0.0;
  // A box centre is on the object, up to ~5 cm above the table, so its table point moves a few cm
  // with the viewpoint (yaw turns the camera on a 9 cm radius); the sorting scenes keep objects
  // >= 10 cm apart.
  c.fsm.object_match_m = 0.07;
  c.fsm.object_timeout_us = static_cast<std::int64_t>(std::max(20000.0, 60.0 * cycle_ms) * 1000.0);
  // The table top is the work surface: close the jaws at the latest when their midpoint is
  // 12 mm above it (the centre height of a 2-3 cm object lying on the table), whatever the
  // box looks like. The jaws sit wrist_to_jaw_m ahead of the pivot.
  c.fsm.approach_floor_enabled = true;
  c.fsm.approach_floor_jaw_z_m = 0.012;
  c.fsm.jaw_reach_m = arm.geometry.wrist_to_jaw_m;
  // A close box 1.3x wider than tall lies along the jaws (the hard level's marker and
  // screwdriver, whose boxes were 1.5-6x wider than tall at GRASP when they failed as too
  // large): turn a quarter about the jaws before closing. The brown block's box is about square
  // there (0.69 x 0.77), so it closes directly.
  c.fsm.orient_aspect = 1.3;
}

}  // namespace

control::ControlConfig control_config_for_sim(const sim::WorldConfig& world, const LatencyConfig& latency) {
  control::ControlConfig c;
  const sim::SimArmConfig& arm = world.arm;
  const double loop_s = static_cast<double>(kLoopPeriodUs) * 1e-6;

  set_arm_limits(arm, loop_s, c);
  set_controller(c);
  set_fsm_search(search_start_pose(), c);
  const double cycle_ms = set_fsm_timing(latency, c);
  set_fsm_grasp_and_memory(arm, cycle_ms, c);
  return c;
}

}  // namespace grasp::experiments
