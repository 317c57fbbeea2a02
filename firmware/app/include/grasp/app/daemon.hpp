#pragma once
// `grasp-fw run`: the whole firmware daemon wired together.
//
//   camera(s) --capture thread--> JpegEncoder --> Client::submit_frame (latest wins per camera)
//   Client (link thread) --hooks--> TaskBridge --> ControlIo mailboxes (detections, S, task command, link up)
//   RT loop thread: ControlTick = ControlIo -> TaskController::step -> arm mixing -> ServoOutput
//   main thread: signals (asio signal_set), telemetry to the host at 5 Hz, counters in the log.
//
// Start (safety.hpp, pose_store.hpp): the loop ramps from the pose saved by the last run (or,
// with none, from neutral at run.start_unknown_slew_fraction of the slew limits) to home before
// the controller takes over; READY=1 goes to systemd after the first tick, WATCHDOG=1 only while
// the loop ticks (watchdog.hpp); a loop stalled for run.loop_stall_ms gets its outputs switched
// off (output_gate.hpp). The commanded pose is saved every run.pose_save_interval_ms while it
// changes, and after the shutdown move.
//
// On SIGINT/SIGTERM the loop is told FaultCode::kShutdown (the FSM commands the safe pose), keeps
// running until the safe pose is reached or the budget (the slew-limited move from the current
// pose, plus run.shutdown_margin_ms) runs out, and only then stops the servo, the cameras and the
// link. The worst-case budget must fit in run.stop_timeout_ms (the unit's TimeoutStopSec). On link
// loss the FSM holds, then goes to the safe pose after hold_timeout; it never moves on stale
// detections.
//
// The config file is grasp-fw's JSON config (firmware/app/config.hpp) plus these sections, which
// this daemon reads itself:
//   "link":        grasp::link::parse_client_config (host, port, robot_name, psk, heartbeats, backoff)
//   "calibration": calib::shelf_calibration_from_json (shelf image -> gantry); identity if absent
//
// A config that drives real servos (run.backend "hardware", or "config" with a servo backend other
// than "sim") must have both calibrations: "control.arm.actuators" (grasp-fw calibrate-servos) and
// "calibration" (grasp-fw calibrate-shelf); without them it is refused with a message naming the
// section and the command that makes it. The sim and replay backends run without them.
//   "run":         {"backend": "config"|"sim"|"replay"|"hardware", "sim_seed": 1,
//                   "telemetry_period_ms": 200, "stats_interval_s": 30, "log_level": "info",
//                   "sim_realtime": false, "sim_reply_latency_ms": 100, "sim_reply_timeout_ms": 2000,
//                   "exit_when_done": false, "state_dir": "", "pose_save_interval_ms": 2000,
//                   "start_unknown_slew_fraction": 0.25, "shutdown_margin_ms": 1000,
//                   "stop_timeout_ms": 20000, "loop_stall_ms": 500, "sim_physics": "kinematic"}
//   run.sim_physics: the sim world's physics engine, "kinematic" or "mujoco" (firmware/sim/physics.hpp).
//   run.state_dir "" = $STATE_DIRECTORY, else /var/lib/grasp; with --backend sim no pose file is
//   used unless run.state_dir is set (a simulated world starts fresh every run).
//
// Sim backend: by default the world, the RT loop and the cameras run in lockstep on simulated
// time, faster than real time, with frames and replies over the real link (sim_lockstep.hpp);
// --realtime (run.sim_realtime) paces the world on the wall clock instead, for watching.
//
// Exit codes: 0 clean shutdown; 1 runtime failure (a device or the loop could not start);
// 2 bad config or flags.
//
// load_daemon_config is the one parser of that file: `run`, `check-config` and `probe` all use it,
// so a file check-config accepts is a file run accepts, and the other way round.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "grasp/app/config.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/link/client.hpp"

namespace grasp::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitConfig = 2;

struct RunOptions {
  std::string config_path;       // required
  std::string backend;           // "", "sim", "replay", "hardware": overrides run.backend
  std::string host;              // overrides link.host
  int port = -1;                 // overrides link.port
  std::string psk_file;          // overrides link.psk_* (env GRASP_LINK_PSK also does)
  std::string robot_name;        // overrides link.robot_name
  std::string log_level;         // overrides run.log_level
  double duration_s = 0;         // > 0: shut down (as on SIGTERM) after this long (tests, demos)
  bool realtime = false;         // sim backend: pace the world in real time instead of lockstep
  bool exit_when_done = false;   // shut down (safe pose first) when the task ends DONE
  double task_time_limit_s = 0;  // > 0: shut down (safe pose first) if the task is not DONE after
                                 // this long on the loop clock (simulated time in lockstep)
  std::string sim_result;        // sim backend: write the world's ground truth here at exit (JSON)
  // false for `probe`: it opens the devices before they are calibrated (the bring-up order is
  // probe -> jog -> calibrate), so it must read a file that `run` would still refuse.
  bool require_calibrations = true;
};

// The "run" section (see above).
struct RunSection {
  std::string backend = "config";
  std::int64_t sim_seed = 1;
  std::int64_t telemetry_period_ms = 200;
  std::int64_t stats_interval_s = 30;
  std::string log_level = "info";
  bool sim_realtime = false;                   // sim backend: pace the world in real time (for watching)
  std::int64_t sim_reply_latency_ms = 100;     // lockstep: capture -> reply, simulated
  std::int64_t sim_reply_timeout_ms = 2'000;   // lockstep: real time to wait for a reply
  bool exit_when_done = false;                 // shut down (safe pose first) when a task ends DONE
  std::string state_dir;                       // "" = $STATE_DIRECTORY, else /var/lib/grasp (pose_store.hpp)
  std::int64_t pose_save_interval_ms = 2'000;  // save the commanded pose this often while it changes
  double start_unknown_slew_fraction = 0.25;   // start ramp from neutral: this fraction of the slew limits
  std::string sim_physics = "kinematic";       // sim backend: "kinematic" | "mujoco"
  std::int64_t shutdown_margin_ms = 1'000;     // added to the slew-limited move to the safe pose
  std::int64_t stop_timeout_ms = 20'000;       // the unit's TimeoutStopSec: the budget must fit in it
  std::int64_t loop_stall_ms = 500;            // a loop without a tick for this long: outputs off; 0 = off
};

// What the shutdown needs besides the move and the margin (joining the threads, stopping the
// link, saving the pose): check-config keeps worst move + margin + this within stop_timeout_ms.
inline constexpr std::int64_t kShutdownExitAllowanceMs = 2'000;

// The whole config file, validated, with RunOptions' overrides applied (backend, host, port,
// robot name, key; GRASP_LINK_PSK from the environment as documented).
struct DaemonConfig {
  RunSection run;
  link::ClientConfig link;
  calib::ShelfCalibration calibration;  // identity when the file has no "calibration"
  app::FwConfig fw;
};

// Every section is checked even after an earlier one failed, so one pass over a file lists its
// problems: one message per section at fault (the first problem in it), each naming the key,
// e.g. "link.port: must be in [1, 65535], got 0". `config` is set iff `errors` is empty.
struct DaemonConfigLoad {
  std::optional<DaemonConfig> config;
  std::vector<std::string> errors;
};

// Reads options.config_path (strict JSON, an object) and parses it; file errors name the file.
DaemonConfigLoad load_daemon_config(const RunOptions& options);
DaemonConfigLoad parse_daemon_config(const nlohmann::json& file, const RunOptions& options);
// The effective config as JSON (check-config prints it); never the key material.
nlohmann::json to_json(const DaemonConfig& config);

int run_daemon(const RunOptions& options);

}  // namespace grasp::app
