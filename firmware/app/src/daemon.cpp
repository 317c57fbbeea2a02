// run_daemon: load the config (daemon_config.cpp), build the backends (daemon_backends.cpp), wire
// the control loop and the link over them (daemon_impl.hpp), run, and shut down safe pose first
// (daemon_stop.cpp).
#include "grasp/app/daemon.hpp"
#include "grasp/log/daemon_log.hpp"

#include <chrono>
#include <thread>

#include <spdlog/spdlog.h>

#include "daemon_impl.hpp"
#include "grasp/app/config.hpp"

namespace grasp::app {
namespace detail {

int Daemon::wire(const link::ClientConfig& link_cfg) {
  if (auto s = b_.servo->start(); !s) {
    spdlog::error("servo: {}", s.error().describe());
    return kExitRuntime;
  }
  const StartPlan plan = plan_start(cfg_, b_, controller_.arm());
  pose_saver_.emplace(plan.pose_file, run_.pose_save_interval_ms * 1000);
  gate_ = std::make_unique<OutputGate>(*b_.servo);
  auto tick = ControlTick::create(controller_, *gate_, io_, plan.ramp);
  if (!tick) {
    spdlog::error("control: {}", tick.error().describe());
    b_.servo->stop();
    return kExitRuntime;
  }
  tick_ = std::move(*tick);
  cc_ = link_cfg;
  cc_.now_us = [this] { return b_.clock.now_us(); };
  auto client = link::Client::create(cc_, make_hooks());
  if (!client) {
    spdlog::error("link: {}", client.error().describe());
    b_.servo->stop();
    return kExitConfig;
  }
  client_ = std::move(*client);
  if (!b_.lockstep) return kExitOk;
  std::vector<SimCameraEntry> entries;
  for (auto& c : b_.cams) {
    const auto& settings = c.id == CameraId::kEffector ? fw_.effector_camera : fw_.shelf_camera;
    entries.push_back({static_cast<sim::SimCamera*>(c.camera.get()), c.id, settings.capture.fps});
  }
  SimLockstepConfig lc;
  lc.reply_latency_us = run_.sim_reply_latency_ms * 1000;
  lc.reply_timeout_wall_us = run_.sim_reply_timeout_ms * 1000;
  lc.jpeg_quality = fw_.jpeg_quality;
  stepper_driver_ = std::make_unique<SimLockstep>(b_.world, *b_.sim_clock, *client_, io_, std::move(entries), lc);
  if (auto s = stepper_driver_->start(); !s) {
    spdlog::error("sim: {}", s.error().describe());
    b_.servo->stop();
    return kExitRuntime;
  }
  return kExitOk;
}

link::ClientHooks Daemon::make_hooks() {
  link::ClientHooks hooks;
  hooks.on_link_change = [this](bool up) { io_.link_up.store(up, std::memory_order_relaxed); };
  hooks.on_task = [this](const link::TaskUpdate& u) { on_task(u); };
  hooks.on_detections = [this](const link::DetectionUpdate& u) {
    if (stepper_driver_) return stepper_driver_->on_detections(u, bridge_);  // delivered on simulated time
    bridge_.publish(u, io_);
  };
  return hooks;
}

void Daemon::on_task(const link::TaskUpdate& u) {
  if (bridge_.is_current(u.task)) {
    spdlog::info("task {}: re-sent by the host (reconnect); continuing", u.task.task_id);
    return;
  }
  auto t = bridge_.set_task(u.task);
  if (!t) {
    spdlog::error("task {} refused: {}", u.task.task_id, t.error().message);
    return;
  }
  TaskCommand& cmd = io_.commands.back();
  cmd.seq = ++command_seq_;
  cmd.kind = TaskCommand::Kind::kStart;
  cmd.task = *t;
  io_.commands.publish();
  task_started_.store(true);
  std::int64_t unset = -1;
  task_start_loop_us_.compare_exchange_strong(unset, b_.loop_clock->now_us());
  if (stepper_driver_) stepper_driver_->on_task();
  spdlog::info("task {} started: \"{}\" ({} groups)", u.task.task_id, u.task.goal.instruction, t->group_count);
}

void Daemon::start_threads() {
  if (stepper_driver_) {
    stepper_ = std::thread([this] { stepper_driver_->run(world_stop_); });
  } else if (b_.world) {
    // Real-time stepping: the world follows the loop clock (the RT loop sleeps on SteadyClock).
    stepper_ = std::thread([this] {
      while (!world_stop_.load()) {
        b_.world->step_to(b_.clock.now_us() - b_.world_offset_us);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
  }
  loop_ = std::make_unique<RtLoop>(*b_.loop_clock, fw_.loop);
  rt_ = std::thread([this] {
    const auto report = make_thread_realtime(fw_.loop);
    spdlog::info("rt loop: {} Hz, {}", fw_.loop.rate_hz, report.summary());
    loop_->run(*tick_, loop_stop_);
  });
  start_watchdog();
  client_->start();
}

int Daemon::start_captures() {
  int rc = kExitOk;
  for (auto& c : b_.cams) {
    if (stepper_driver_) break;  // the stepper captures on simulated time
    auto t = std::make_unique<CaptureThread>(*c.camera, c.id, *client_, fw_.jpeg_quality, c.offset_us);
    if (auto s = t->start(); !s) {
      spdlog::error("camera {}: {}", to_string(c.id), s.error().describe());
      rc = kExitRuntime;
      break;
    }
    captures_.push_back(std::move(t));
  }
  spdlog::info("grasp-fw running: robot '{}' -> {}:{}, {} camera(s), servo {} channels{}", cc_.robot_name, cc_.host,
               cc_.port, stepper_driver_ ? b_.cams.size() : captures_.size(), b_.servo->channel_count(),
               stepper_driver_ ? fmt::format(", sim lockstep (reply latency {} ms)", run_.sim_reply_latency_ms)
                               : std::string(b_.world ? ", sim real time" : ""));
  return rc;
}

// Signals, --duration, and the telemetry timer (which also ends a finished or overdue task).
void Daemon::run_main_thread(int rc) {
  boost::asio::signal_set signals(main_io_, SIGINT, SIGTERM);
  signals.async_wait([this](const boost::system::error_code& ec, int sig) {
    if (!ec) spdlog::info("signal {}: going to the safe pose, then shutting down", sig);
    main_io_.stop();
  });
  boost::asio::steady_timer duration_timer(main_io_);
  if (o_.duration_s > 0) {
    duration_timer.expires_after(std::chrono::milliseconds(static_cast<std::int64_t>(o_.duration_s * 1000)));
    duration_timer.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) spdlog::info("--duration reached: going to the safe pose, then shutting down");
      main_io_.stop();
    });
  }
  last_stats_us_ = b_.clock.now_us();
  arm_telemetry();
  if (rc == kExitOk) main_io_.run();
}

void Daemon::arm_telemetry() {
  telemetry_timer_.expires_after(std::chrono::milliseconds(run_.telemetry_period_ms));
  telemetry_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) on_telemetry_timer();
  });
}

void Daemon::on_telemetry_timer() {
  if (stopping_) {
    // Taken by the link thread at least one full period ago: its write has finished.
    stop_quiet_periods_ = client_->telemetry_pending() ? 0 : stop_quiet_periods_ + 1;
    if (stop_quiet_periods_ >= 2 || b_.clock.now_us() >= stop_deadline_us_) {
      main_io_.stop();
    } else {
      arm_telemetry();
    }
    return;
  }
  if (io_.telemetry.refresh()) {
    pose_saver_->maybe_save(io_.telemetry.latest().joints, b_.clock.now_us());
    if (!on_telemetry(io_.telemetry.latest())) return;
  }
  log_stats();
  arm_telemetry();
}

// The loop's newest output: logged state changes, telemetry to the host, the task's end. False
// when the timer must not be re-armed here.
bool Daemon::on_telemetry(const control::TickOutput& out) {
  if (!ramp_logged_ && !tick_->ramping()) {
    ramp_logged_ = true;
    spdlog::info("start: ramp {} after {} ticks ({:.1f} s); the controller has the arm",
                 out.state == control::TaskState::kFault ? "interrupted by a fault" : "at home", tick_->ramp_ticks(),
                 static_cast<double>(tick_->ramp_ticks()) / fw_.loop.rate_hz);
  }
  if (out.state != last_.state)
    spdlog::info("fsm: {} -> {}", control::to_string(last_.state), control::to_string(out.state));
  if (out.station != last_.station) spdlog::info("fsm: search station {}", out.station);
  if (out.objects_given_up > last_.objects_given_up) {
    spdlog::info("fsm: gave up on an object at station {} ({} this task)", out.station, out.objects_given_up);
  }
  last_ = out;
  proto::TelemetryMsg tm;
  tm.fsm_state = std::string(control::to_string(out.state));
  tm.joint_targets.assign(out.joints.data(), out.joints.data() + out.joints.size());
  tm.loop.ticks = loop_->live_ticks();
  tm.loop.overruns = loop_->live_overruns();
  tm.placed = out.placed_total;
  tm.has_target = out.has_target;
  if (out.has_target) {
    tm.target_group = out.target.group;
    tm.target_box = out.target.box;
  }
  client_->submit_telemetry(tm);
  if (run_.exit_when_done && task_started_.load() && out.state == control::TaskState::kDone) {
    spdlog::info("task done ({} placed): going to the safe pose, then shutting down", out.placed_total);
    stopping_ = true;
    stop_deadline_us_ = b_.clock.now_us() + 2'000'000;
    arm_telemetry();
    return false;
  }
  const std::int64_t started = task_start_loop_us_.load();
  if (o_.task_time_limit_s > 0 && started >= 0 && out.state != control::TaskState::kDone &&
      static_cast<double>(b_.loop_clock->now_us() - started) * 1e-6 > o_.task_time_limit_s) {
    spdlog::warn(
        "task not done after {:.0f} s (--task-time-limit; {} placed): going to the safe pose, then "
        "shutting down",
        o_.task_time_limit_s, out.placed_total);
    main_io_.stop();
    return false;
  }
  return true;
}

void Daemon::log_stats() {
  const std::int64_t now = b_.clock.now_us();
  if (run_.stats_interval_s <= 0 || now - last_stats_us_ < run_.stats_interval_s * 1'000'000) return;
  last_stats_us_ = now;
  const auto s = client_->stats();
  spdlog::info("stats: link {} ({} sessions), frames {} sent / {} dropped, {} detections, loop {} ticks / {} overruns",
               client_->status().up ? "up" : "down", s.sessions, s.frames_sent, s.frames_dropped, s.detections_received,
               loop_->live_ticks(), loop_->live_overruns());
}

int Daemon::run() {
  start_threads();
  const int rc = start_captures();
  run_main_thread(rc);
  return finish(rc);
}

}  // namespace detail

int run_daemon(const RunOptions& o) {
  // ---- configuration (all errors: exit 2) ----
  auto loaded = load_daemon_config(o);
  if (!loaded.config) {
    for (const auto& e : loaded.errors) spdlog::error("{}: {}", o.config_path, e);
    return kExitConfig;
  }
  const DaemonConfig& cfg = *loaded.config;
  grasp::log::apply_level(cfg.run.log_level);  // SPDLOG_LEVEL, when set, wins

  // ---- backends (errors: exit 1) ----
  detail::DaemonBackends backends;
  if (const int rc = detail::build_backends(cfg, backends); rc != kExitOk) return rc;

  // ---- control + link, then run ----
  detail::Daemon daemon(o, cfg, backends);
  if (const int rc = daemon.wire(cfg.link); rc != kExitOk) return rc;
  return daemon.run();
}

}  // namespace grasp::app
