// The daemon's safety at run time (daemon_impl.hpp): the systemd watchdog and what a stalled loop
// does, and the shutdown: the safe pose within its budget, then the outputs off and the pose saved.
#include <chrono>
#include <thread>

#include <spdlog/spdlog.h>

#include "daemon_impl.hpp"
#include "grasp/app/safety.hpp"

namespace grasp::app::detail {

// READY=1 after the first tick, WATCHDOG=1 while the loop ticks; a stall switches the outputs off.
void Daemon::start_watchdog() {
  WatchdogConfig wc;
  // In lockstep the loop waits for the host's replies on simulated time: a pause is no stall.
  wc.stall_limit_us = b_.lockstep ? 0 : run_.loop_stall_ms * 1000;
  wc.ping_interval_us = systemd_ping_interval_us();
  wc.ready_status = fmt::format("rt loop ticking at {} Hz; robot '{}' -> {}:{}", fw_.loop.rate_hz, cc_.robot_name,
                                cc_.host, cc_.port);
  if (wc.ping_interval_us > 0 && wc.stall_limit_us >= 2 * wc.ping_interval_us) {
    spdlog::warn(
        "watchdog: run.loop_stall_ms {} ms is not shorter than WatchdogSec: systemd kills a stalled loop "
        "before the outputs are switched off",
        run_.loop_stall_ms);
  }
  spdlog::info("watchdog: READY=1 after the first tick; {}; stall limit {}",
               wc.ping_interval_us > 0
                   ? fmt::format("WATCHDOG=1 every {} ms while the loop ticks", wc.ping_interval_us / 1000)
                   : std::string("no WatchdogSec, no WATCHDOG=1"),
               wc.stall_limit_us > 0 ? fmt::format("{} ms (then outputs off)", run_.loop_stall_ms)
                                     : std::string("off (sim lockstep)"));
  watchdog_ = std::make_unique<LoopWatchdog>(
      wc, [this] { return loop_->live_ticks(); }, [this] { on_loop_stall(); });
  watchdog_thread_ = std::make_unique<LoopWatchdogThread>(*watchdog_);
  watchdog_thread_->start();
}

// Outputs off rather than to the safe pose: the loop that would slew there is the one that
// stopped, and a pose commanded from another thread would skip the slew limit.
void Daemon::on_loop_stall() {
  const bool off = gate_->disable();
  spdlog::error(
      "watchdog: rt loop stalled (no tick for {} ms, run.loop_stall_ms) at tick {}: {}; no more "
      "WATCHDOG=1, systemd restarts the service after WatchdogSec",
      run_.loop_stall_ms, loop_->live_ticks(),
      off ? "servo outputs switched off (no pulse)"
          : "servo outputs NOT switched off (the loop is stuck inside a servo write)");
}

// Until the FSM commands the safe pose and the commanded pose is there (the claw may stay closed
// on a carried object: safe_pose_keeps_claw), or the budget runs out. The budget is measured on
// the loop clock (simulated time in lockstep), with the unit's stop timeout as a wall-clock cap.
void Daemon::wait_for_safe_pose() {
  SafeStop stop(controller_.arm(), controller_.fsm_config(), loop_->period_us(), run_.shutdown_margin_ms * 1000);
  const control::JointVector from = io_.telemetry.refresh() ? io_.telemetry.latest().joints : last_.joints;
  stop.begin(from, b_.loop_clock->now_us());
  spdlog::info("shutdown: budget {} ms ({} ticks to the safe pose at the slew limits + run.shutdown_margin_ms {} ms)",
               stop.budget_us() / 1000, stop.move_ticks(), run_.shutdown_margin_ms);
  const std::int64_t wall_cap = b_.clock.now_us() + (run_.stop_timeout_ms - kShutdownExitAllowanceMs) * 1000;
  SafeStop::Verdict v = SafeStop::Verdict::kMoving;
  while (v == SafeStop::Verdict::kMoving && b_.clock.now_us() < wall_cap) {
    const std::int64_t now = b_.loop_clock->now_us();
    v = io_.telemetry.refresh() ? stop.observe(io_.telemetry.latest(), now) : stop.poll(now);
    if (v == SafeStop::Verdict::kMoving) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double took_s = static_cast<double>(stop.elapsed_us(b_.loop_clock->now_us())) * 1e-6;
  if (v == SafeStop::Verdict::kReached) {
    spdlog::info("shutdown: safe pose reached after {:.2f} s: switching the outputs off", took_s);
  } else {
    spdlog::warn("shutdown: safe pose NOT confirmed after {:.2f} s (budget {} ms): switching the outputs off anyway",
                 took_s, stop.budget_us() / 1000);
  }
}

// Shutdown, safe pose first: the loop is told kShutdown and keeps running until the safe pose is
// reached or its budget ran out; only then stop the loop, the cameras, the link, the servo (outputs
// off), and save the pose.
int Daemon::finish(int rc) {
  notify_systemd("STOPPING=1\nSTATUS=going to the safe pose");
  io_.external_fault.store(static_cast<std::uint8_t>(control::FaultCode::kShutdown), std::memory_order_relaxed);
  if (stepper_driver_) stepper_driver_->release();  // simulated time must go on without the host
  wait_for_safe_pose();
  watchdog_thread_->stop();  // the loop stops on purpose now
  loop_stop_.store(true);
  if (stepper_driver_) {
    // The loop sleeps on simulated time: closing the clock wakes it (and the stepper) for good.
    world_stop_.store(true);
    b_.sim_clock->close();
    if (stepper_.joinable()) stepper_.join();
  }
  rt_.join();
  captures_.clear();
  client_->stop();
  b_.servo->stop();
  pose_saver_->save_now(tick_->last_output().joints, true);  // the loop thread has been joined
  world_stop_.store(true);
  if (b_.world) b_.world->close();
  if (stepper_.joinable()) stepper_.join();
  const auto& st = loop_->stats();
  if (stepper_driver_) {
    const auto ls = stepper_driver_->stats();
    spdlog::info("sim lockstep: {:.1f} s simulated, {} frames sent, {} replies, {} abandoned, trajectory hash {}",
                 static_cast<double>(ls.sim_time_us) * 1e-6, ls.frames_sent, ls.replies_delivered, ls.frames_abandoned,
                 stepper_driver_->trajectory_hash());
  }
  if (!o_.sim_result.empty() && b_.world) {
    const std::uint64_t h = stepper_driver_ ? stepper_driver_->trajectory_hash() : 0;
    const auto cps = stepper_driver_ ? stepper_driver_->checkpoints() : std::vector<std::uint64_t>{};
    if (auto s = write_sim_result(*b_.world, o_.sim_result, h, cps, b_.world->now_us()); !s) {
      spdlog::error("{}", s.error().describe());
      if (rc == kExitOk) rc = kExitRuntime;
    } else {
      spdlog::info("sim ground truth written to {}", o_.sim_result);
    }
  }
  spdlog::info("grasp-fw stopped: {} ticks, {} overruns", st.ticks, st.overruns);
  return rc;
}

}  // namespace grasp::app::detail
