#pragma once
// The task FSM's parameters (the `fsm` section of the control config, config.hpp). Split out of
// task_controller.hpp so the FSM's parts (object_memory.hpp, search_pattern.hpp) can be built
// from the same config without depending on the controller.

#include <array>
#include <cstddef>
#include <cstdint>

#include "grasp/control/types.hpp"

namespace grasp::control {

inline constexpr std::size_t kMaxSearchStations = 8;

struct FsmConfig {
  std::int64_t stale_after_us = 1'000'000;   // detections older than this -> HOLD
  std::int64_t hold_timeout_us = 3'000'000;  // in HOLD this long -> safe pose
  double tau_similarity = 0.8;               // τ_S: S >= τ_S ends the task
  int terminate_missed_frames = 20;          // N: frames with no object of interest -> next station / DONE
  int lost_frames = 5;                       // ALIGN/APPROACH frames without target -> SEARCH
  int align_frames = 2;                      // consecutive centred frames to finish ALIGN
  // ALIGN is done when the target's raw image error |b - (0.5, 0.5)| is within this on both
  // axes (normalized image units). Separate from the controller's deadband so a loop without
  // a deadband (the paper's ablation) can still finish aligning under sensor noise.
  double align_tolerance = 0.02;
  bool open_loop = false;             // ablation: adjust once, then approach + grasp
  double tau_close = 0.2;             // τ_close on A(B) = w·h (normalized)
  std::int64_t grasp_us = 800'000;    // claw closing time when the gripper cannot report
  std::int64_t release_us = 600'000;  // claw opening time
  std::int64_t settle_us = 200'000;   // dwell after a gantry move reaches its target
  bool safe_pose_keeps_claw = true;   // do not drop a carried object when going safe
  // SEARCH scan: yaw sweeps a triangle wave over [yaw_min, yaw_max] at a fixed pitch,
  // with the gantry at the search position.
  double search_yaw_min_deg = -60.0;
  double search_yaw_max_deg = 60.0;
  std::int64_t search_period_us = 8'000'000;
  double search_pitch_deg = -30.0;
  GantryTarget search_position{0.30, 0.20, 0.35};
  // Multi-station search (extension): the claw reaches only a few cm around the gantry
  // pivot, so SEARCH sweeps at station i, and after terminate_missed_frames frames with no
  // object of interest moves the gantry to station i+1 (slew-limited, settle_us) and sweeps
  // again. Frames that see one do not count, but only an object the arm centred on (ALIGN ->
  // APPROACH) restarts the count: a flickering false positive cannot keep a station alive. The task ends (DONE) only
  // when every station came up empty in a row. Frames captured before the gantry settled at a station describe another
  // place and are ignored in SEARCH. Count 0 = the single station search_position.
  std::uint32_t search_station_count = 0;
  std::array<GantryTarget, kMaxSearchStations> search_stations{};
  // A station where something is seen but nothing gets delivered (out of reach, never
  // centred) is abandoned after this long, counted from when the gantry first settled there
  // (or from the last delivery), checked in SEARCH and ALIGN; it counts as empty. 0 = never.
  std::int64_t station_timeout_us = 0;
  // Missed-grasp detection without gripper feedback (extension): after LIFT, look at up to
  // verify_frames fresh frames. A held object moves with the eye-in-hand camera, so it stays
  // where its box was at GRASP, as large; a missed one stays on the table and shrinks or
  // moves in the image. Held: a target-group box centred within verify_radius of the GRASP
  // box with at least verify_area_ratio of its area. Missed: the target group is seen and no
  // box is held-like -> claw open, back to SEARCH, one retry. No detection at all for
  // verify_frames frames gives the benefit of the doubt (PLACE). verify_frames 0 = off.
  int verify_frames = 0;
  double verify_radius = 0.15;
  double verify_area_ratio = 0.5;
  // Consecutive missed grasps (vision or gripper feedback) tolerated at one station; one
  // more and the station is abandoned as if empty.
  int max_grasp_retries = 2;
  // Latency compensation (extension): a detection describes the frame captured capture_us
  // ago, so ALIGN/APPROACH apply the controller's increments to the pose the arm had at
  // capture time (from a pose history), not to the current setpoint; otherwise every
  // correction is applied again for each frame still in flight and the loop overshoots.
  // The target lock's match position is moved by the arm's own motion between captures,
  // using the effector camera's field of view.
  // APPROACH with the approach axis at its end of travel and the target still not "close":
  // true = grasp from there anyway (as close as it gets); false = the target is out of reach
  // from this station: raise and move on to the next station (the station counts as empty).
  bool grasp_when_exhausted = true;
  bool latency_compensation = true;
  // Object memory (extension): an object the arm cannot deliver (too thin, flat, out of reach,
  // never centred) stays on the table and is seen again at every sweep, so without a memory a
  // task never comes up empty and never ends. An object is identified by its group and where
  // its box centre lies on the table (table_point.hpp: the camera ray from the pose at capture
  // time, through the camera mount below, meets the plane z = table_z_m), within
  // object_match_m. An attempt at it begins when the arm has centred on it (ALIGN -> APPROACH).
  // After max_object_attempts attempts that did not deliver it, SEARCH and ALIGN ignore it for
  // the rest of the task, from every station. One found out of reach, or not grasped within
  // object_timeout, is ignored from that station only. 0 = no memory.
  int max_object_attempts = 3;
  double object_match_m = 0.04;
  double table_z_m = 0.0;
  // The effector camera on the claw (see table_point.hpp; fields of view below).
  double camera_forward_m = 0.09;
  double camera_up_m = 0.02;
  double camera_tilt_deg = 15.95;
  // An object not grasped within this long of its acquisition is given up at once (ALIGN that
  // never converges, APPROACH that never gets close). 0 = never.
  std::int64_t object_timeout_us = 0;
  double camera_hfov_deg = 62.2;  // PiCam v2
  double camera_vfov_deg = 48.8;
  // APPROACH advances `approach_axis` by `approach_step_per_frame` each new frame
  // (signed, in that joint's unit); LIFT moves it back to `lift_to`.
  Joint approach_axis = Joint::kGantryZ;
  double approach_step_per_frame = -0.01;
  double lift_to = 0.35;
  // Work-surface stop (extension; needs approach_axis = gantry z): "close" also when the jaw
  // midpoint has come down to approach_floor_jaw_z_m, its height computed from the joints as
  // gantry_z - jaw_reach_m * sin(pitch) (the jaws sit jaw_reach_m ahead of the wrist pivot
  // along the approach direction; +pitch tilts it down). The descent stops there. The box
  // area is a poor depth cue for long, flat or partly detected objects (a 13 cm marker fills
  // the frame 7 cm short of the jaws; the scissors' handles never do), while an object on a
  // table lies on a surface whose height the arm knows. Off by default (the paper's area rule).
  bool approach_floor_enabled = false;
  double approach_floor_jaw_z_m = 0.0;
  double jaw_reach_m = 0.16;
  // Quarter turn before closing (extension): roll is fixed, so the jaws close along the image's
  // x axis. When APPROACH is about to close and the target's box is at least orient_aspect times
  // wider than tall, the object lies along the jaws (the box cannot say which way it is tilted,
  // but a quarter turn puts it within 45 deg of across them either way): turn yaw by 90 deg
  // about the jaw midpoint (the gantry moves so the jaws stay over the object, using jaw_reach_m
  // and pitch), wait for a frame captured after the turn, then close. Once per approach.
  // 0 = off (the paper).
  double orient_aspect = 0.0;
};

}  // namespace grasp::control
