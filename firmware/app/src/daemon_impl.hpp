#pragma once
// run_daemon's Daemon (private to firmware/app/src): the loop and the link over the backends.
//   daemon.cpp       wiring (ControlTick over the output gate, the link's hooks, the lockstep
//                    driver), the threads, the main thread's telemetry, stats and pose saves
//   daemon_stop.cpp  the systemd watchdog and the loop-stall reaction, and the shutdown: safe pose
//                    within its budget, then outputs off and the pose saved

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <thread>
#include <utility>  // before asio: boost 1.74's awaitable.hpp needs std::exchange
#include <vector>

#include <boost/asio.hpp>

#include "daemon_parts.hpp"
#include "grasp/app/bridge.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/app/output_gate.hpp"
#include "grasp/app/rt_loop.hpp"
#include "grasp/app/sim_lockstep.hpp"
#include "grasp/app/watchdog.hpp"
#include "grasp/link/client.hpp"

namespace grasp::app::detail {

// The loop and the link over the backends, from wiring to the end of the shutdown.
class Daemon {
 public:
  Daemon(const RunOptions& o, const DaemonConfig& cfg, DaemonBackends& b)
      : o_(o), cfg_(cfg), run_(cfg.run), fw_(cfg.fw), b_(b), controller_(cfg.fw.control), bridge_(cfg.calibration) {}

  // ControlTick over the started servo, the link's hooks into the loop's mailboxes, the client,
  // the lockstep driver. Errors are logged; returns kExitOk or the exit code.
  int wire(const link::ClientConfig& link_cfg);
  // Threads, the main thread's loop until a signal, --duration or the task's end, then shutdown.
  int run();

 private:
  link::ClientHooks make_hooks();
  void on_task(const link::TaskUpdate& u);
  void start_threads();
  int start_captures();
  void run_main_thread(int rc);
  void arm_telemetry();
  void on_telemetry_timer();
  bool on_telemetry(const control::TickOutput& out);
  void log_stats();
  void start_watchdog();
  void on_loop_stall();
  void wait_for_safe_pose();
  int finish(int rc);

  const RunOptions& o_;
  const DaemonConfig& cfg_;
  const RunSection& run_;
  const FwConfig& fw_;
  DaemonBackends& b_;
  ControlIo io_;
  control::TaskController controller_;
  std::unique_ptr<OutputGate> gate_;  // what the loop writes through: the watchdog can close it
  std::unique_ptr<ControlTick> tick_;
  std::optional<PoseSaver> pose_saver_;
  bool ramp_logged_ = false;
  std::unique_ptr<SimLockstep> stepper_driver_;  // lockstep only; created with the client
  TaskBridge bridge_;                            // used on the link thread only
  std::uint64_t command_seq_ = 0;
  std::atomic<bool> task_started_{false};
  std::atomic<std::int64_t> task_start_loop_us_{-1};  // loop clock, first task
  link::ClientConfig cc_;
  std::unique_ptr<link::Client> client_;
  std::atomic<bool> loop_stop_{false};
  std::atomic<bool> world_stop_{false};
  std::thread stepper_;
  std::unique_ptr<RtLoop> loop_;
  std::thread rt_;
  std::unique_ptr<LoopWatchdog> watchdog_;  // reads loop_'s counter
  std::unique_ptr<LoopWatchdogThread> watchdog_thread_;
  std::vector<std::unique_ptr<CaptureThread>> captures_;
  boost::asio::io_context main_io_;
  boost::asio::steady_timer telemetry_timer_{main_io_};
  control::TickOutput last_{};
  std::int64_t last_stats_us_ = 0;
  // --exit-when-done: the DONE telemetry goes out with the link's next heartbeat, so stop only
  // once the link has taken it, one period later (the write to finish), or after 2 s at most.
  bool stopping_ = false;
  int stop_quiet_periods_ = 0;
  std::int64_t stop_deadline_us_ = 0;
};

}  // namespace grasp::app::detail
