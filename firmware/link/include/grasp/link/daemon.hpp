#pragma once
// `grasp-fw run`: the whole firmware daemon wired together.
//
//   camera(s) --capture thread--> JpegEncoder --> Client::submit_frame (latest wins per camera)
//   Client (link thread) --hooks--> TaskBridge --> ControlIo mailboxes (detections, S, task command, link up)
//   RT loop thread: ControlTick = ControlIo -> TaskController::step -> arm mixing -> ServoOutput
//   main thread: signals (asio signal_set), telemetry to the host at 5 Hz, counters in the log.
//
// On SIGINT/SIGTERM the loop is told FaultCode::kShutdown (the FSM commands the safe pose), keeps
// running until the safe pose is reached (or shutdown_timeout_ms), and only then stops the servo,
// the cameras and the link. On link loss the FSM holds, then goes to the safe pose after
// hold_timeout; it never moves on stale detections.
//
// The config file is grasp-fw's JSON config (firmware/app/config.hpp) plus these sections, which
// this daemon reads itself:
//   "link":        grasp::link::parse_client_config (host, port, robot_name, psk, heartbeats, backoff)
//   "calibration": calib::shelf_calibration_from_json (shelf image -> gantry); identity if absent
//   "run":         {"backend": "config"|"sim"|"replay"|"hardware", "sim_seed": 1, "shutdown_timeout_ms": 3000,
//                   "telemetry_period_ms": 200, "stats_interval_s": 30, "log_level": "info",
//                   "sim_realtime": false, "sim_reply_latency_ms": 100, "sim_reply_timeout_ms": 2000,
//                   "exit_when_done": false}
//
// Sim backend: by default the world, the RT loop and the cameras run in lockstep on simulated
// time, faster than real time, with frames and replies over the real link (sim_lockstep.hpp);
// --realtime (run.sim_realtime) paces the world on the wall clock instead, for watching.
//
// Exit codes: 0 clean shutdown; 1 runtime failure (a device or the loop could not start);
// 2 bad config or flags.

#include <cstdint>
#include <string>

namespace grasp::link {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitConfig = 2;

struct RunOptions {
  std::string config_path;  // required
  std::string backend;      // "", "sim", "replay", "hardware": overrides run.backend
  std::string host;         // overrides link.host
  int port = -1;            // overrides link.port
  std::string psk_file;     // overrides link.psk_* (env GRASP_LINK_PSK also does)
  std::string robot_name;   // overrides link.robot_name
  std::string log_level;    // overrides run.log_level
  double duration_s = 0;    // > 0: shut down (as on SIGTERM) after this long (tests, demos)
  bool realtime = false;    // sim backend: pace the world in real time instead of lockstep
  bool exit_when_done = false;  // shut down (safe pose first) when the task ends DONE
  double task_time_limit_s = 0;  // > 0: shut down (safe pose first) if the task is not DONE after
                                 // this long on the loop clock (simulated time in lockstep)
  std::string sim_result;   // sim backend: write the world's ground truth here at exit (JSON)
};

int run_daemon(const RunOptions& options);

}  // namespace grasp::link
