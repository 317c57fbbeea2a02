#include "grasp/link/daemon.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>  // before asio: boost 1.74's awaitable.hpp needs std::exchange
#include <vector>

#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "grasp/app/backends.hpp"
#include "grasp/app/config.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/app/rt_loop.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/link/bridge.hpp"
#include "grasp/link/client.hpp"
#include "grasp/link/client_config.hpp"
#include "grasp/link/json_fields.hpp"
#include "grasp/link/sim_lockstep.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/sim_hal.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::link {
namespace {

Status parse_run_section(const nlohmann::json& j, RunSection& r) {
  constexpr std::string_view p = "run";
  Status s;
  if (!(s = check_known_keys(
            j, p,
            {"backend", "sim_seed", "shutdown_timeout_ms", "telemetry_period_ms", "stats_interval_s", "log_level",
             "sim_realtime", "sim_reply_latency_ms", "sim_reply_timeout_ms", "exit_when_done"}))) {
    return s;
  }
  if (!(s = read_string(j, p, "backend", 16, r.backend))) return s;
  if (!(s = read_int(j, p, "sim_seed", 0, INT64_MAX, r.sim_seed))) return s;
  if (!(s = read_int(j, p, "shutdown_timeout_ms", 0, 60'000, r.shutdown_timeout_ms))) return s;
  if (!(s = read_int(j, p, "telemetry_period_ms", 20, 60'000, r.telemetry_period_ms))) return s;
  if (!(s = read_int(j, p, "stats_interval_s", 0, 86'400, r.stats_interval_s))) return s;
  if (!(s = read_string(j, p, "log_level", 16, r.log_level))) return s;
  if (!(s = read_bool(j, p, "sim_realtime", r.sim_realtime))) return s;
  if (!(s = read_int(j, p, "sim_reply_latency_ms", 0, 60'000, r.sim_reply_latency_ms))) return s;
  if (!(s = read_int(j, p, "sim_reply_timeout_ms", 10, 600'000, r.sim_reply_timeout_ms))) return s;
  if (!(s = read_bool(j, p, "exit_when_done", r.exit_when_done))) return s;
  return {};
}

bool valid_backend(const std::string& b) { return b == "config" || b == "sim" || b == "replay" || b == "hardware"; }
bool valid_level(const std::string& n) {
  return n == "trace" || n == "debug" || n == "info" || n == "warn" || n == "error" || n == "critical" || n == "off";
}

// One camera's capture/encode thread: frames -> JPEG -> the link's latest-wins slot.
class CaptureThread {
 public:
  CaptureThread(hal::Camera& cam, CameraId id, Client& client, int quality, std::int64_t clock_offset_us)
      : cam_(cam), id_(id), client_(client), quality_(quality), offset_us_(clock_offset_us) {}
  ~CaptureThread() { stop(); }

  Status start() {
    auto enc = image::JpegEncoder::create(quality_);
    if (!enc) return enc.error();
    encoder_ = std::move(*enc);
    if (auto s = cam_.start(); !s) return s;
    thread_ = std::thread([this] { run(); });
    return {};
  }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    cam_.stop();
  }
  [[nodiscard]] std::uint64_t errors() const { return errors_.load(); }

 private:
  void run() {
    while (!stop_.load()) {
      auto f = cam_.next_frame(100'000);
      if (!f) {
        if (f.error().code != ErrorCode::kTimeout) {
          errors_.fetch_add(1);
          spdlog::warn("camera {}: {}", to_string(id_), f.error().describe());
          std::this_thread::sleep_for(std::chrono::milliseconds(50));  // a failing device: do not spin
        }
        continue;
      }
      auto jpeg = encoder_->encode(hal::image_view(*f));
      if (jpeg) {
        // Frames are only sent while the link is up (the client refuses them otherwise).
        client_.submit_frame(id_, f->capture_time_us + offset_us_, static_cast<std::uint16_t>(f->width),
                             static_cast<std::uint16_t>(f->height), *jpeg);
      } else {
        errors_.fetch_add(1);
      }
      cam_.release(*f);
    }
  }

  hal::Camera& cam_;
  CameraId id_;
  Client& client_;
  int quality_;
  std::int64_t offset_us_;
  std::unique_ptr<image::JpegEncoder> encoder_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> errors_{0};
};

// The simulated world's ground truth at the end of a run (--sim-result), for scoring a task
// against what really happened: where every object ended up, and its centre in the shelf image.
Status write_sim_result(sim::SimWorld& world, const std::string& path, std::uint64_t trajectory_hash,
                        const std::vector<std::uint64_t>& checkpoints, std::int64_t sim_time_us) {
  nlohmann::json j;
  world.with([&](sim::World& w) {
    sim::Renderer renderer;
    const auto placed = w.placed_boxes(renderer);
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : w.objects()) {
      nlohmann::json oj;
      oj["name"] = o.spec->name;
      oj["support"] = std::string(sim::to_string(o.support));
      oj["shelf"] = o.shelf;
      oj["position_m"] = {o.pose.t.x(), o.pose.t.y(), o.pose.t.z()};
      for (const auto& [name, box] : placed) {
        if (name == o.spec->name) oj["shelf_image_box"] = {box.cx, box.cy, box.w, box.h};
      }
      objects.push_back(oj);
    }
    j["objects"] = objects;
    const auto held = w.held_object();
    j["held"] = held ? nlohmann::json(w.objects()[*held].spec->name) : nlohmann::json();
  });
  j["sim_time_s"] = static_cast<double>(sim_time_us) * 1e-6;
  j["trajectory_hash"] = std::to_string(trajectory_hash);
  nlohmann::json cps = nlohmann::json::array();
  for (std::size_t i = 0; i < checkpoints.size(); ++i) {
    cps.push_back({{"t_s", static_cast<double>((static_cast<std::int64_t>(i) + 1) * SimLockstep::kCheckpointUs) * 1e-6},
                   {"hash", std::to_string(checkpoints[i])}});
  }
  j["trajectory_checkpoints"] = cps;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
    if (!f) return make_error(ErrorCode::kIo, "cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return make_error(ErrorCode::kIo, "cannot rename " + tmp + " to " + path);
  return {};
}

Result<nlohmann::json> read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return make_error(ErrorCode::kNotFound, "cannot read the file");
  auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, "not valid JSON");
  if (!j.is_object()) return make_error(ErrorCode::kInvalidArgument, "must be a JSON object");
  return j;
}

}  // namespace

DaemonConfigLoad parse_daemon_config(const nlohmann::json& file, const RunOptions& o) {
  DaemonConfigLoad out;
  auto& errors = out.errors;
  if (!file.is_object()) {
    errors.push_back("config: must be a JSON object");
    return out;
  }
  DaemonConfig cfg;
  // The daemon's own sections are taken out here; the rest is grasp-fw's (app/config.hpp).
  static constexpr std::string_view kDaemonKeys[] = {"link", "run", "calibration"};
  static constexpr std::string_view kFwKeys[] = {"loop", "servo", "cameras", "jpeg", "control"};
  nlohmann::json fw_j = nlohmann::json::object();
  for (const auto& [key, value] : file.items()) {
    // key is re-bound for the lambda: capturing a structured binding needs C++20 and clang >= 16.
    const auto is = [&key = key](const auto& keys) {
      return std::find(std::begin(keys), std::end(keys), key) != std::end(keys);
    };
    if (is(kFwKeys)) {
      fw_j[key] = value;
    } else if (!is(kDaemonKeys)) {
      errors.push_back(key + ": unknown key (allowed: link, run, calibration, loop, servo, cameras, jpeg, control)");
    }
  }

  // run
  const nlohmann::json run_j = file.contains("run") ? file.at("run") : nlohmann::json::object();
  bool run_ok = true;
  if (auto s = parse_run_section(run_j, cfg.run); !s) {
    errors.push_back(s.error().message);
    run_ok = false;
  }
  if (!o.backend.empty()) cfg.run.backend = o.backend;
  if (!o.log_level.empty()) cfg.run.log_level = o.log_level;
  if (o.realtime) cfg.run.sim_realtime = true;
  if (o.exit_when_done) cfg.run.exit_when_done = true;
  if (run_ok && !valid_backend(cfg.run.backend)) {
    errors.push_back("run.backend: must be config, sim, replay or hardware; got \"" + cfg.run.backend + "\"");
  }
  if (run_ok && !valid_level(cfg.run.log_level)) {
    errors.push_back("run.log_level: must be trace, debug, info, warn, error, critical or off; got \"" +
                     cfg.run.log_level + "\"");
  }

  // link (flags > environment > file, as documented in docs/DAEMONS.md)
  nlohmann::json link_j = file.contains("link") ? file.at("link") : nlohmann::json::object();
  if (link_j.is_object()) {
    if (!o.host.empty()) link_j["host"] = o.host;
    if (o.port >= 0) link_j["port"] = o.port;
    if (!o.robot_name.empty()) link_j["robot_name"] = o.robot_name;
    if (!o.psk_file.empty()) {
      link_j.erase("psk_hex");
      link_j["psk_file"] = o.psk_file;
    } else if (const char* env = std::getenv("GRASP_LINK_PSK"); env != nullptr && *env != '\0') {
      link_j.erase("psk_file");
      link_j["psk_hex"] = env;
    }
  }
  if (auto l = parse_client_config(link_j); l) {
    cfg.link = std::move(*l);
  } else {
    const bool about_key = l.error().message.find("psk") != std::string::npos;
    errors.push_back(l.error().message + (about_key ? " (generate a key with: openssl rand -hex 32)" : ""));
  }

  // calibration
  if (file.contains("calibration")) {
    if (auto c = calib::shelf_calibration_from_json(file.at("calibration")); c) {
      cfg.calibration = *c;
    } else {
      errors.push_back(c.error().message);
    }
  }

  // grasp-fw's sections: parse_fw_config stops at its first problem, so on failure each section
  // is parsed alone to report the first problem of every one of them.
  if (auto fw = app::parse_fw_config(fw_j); fw) {
    cfg.fw = std::move(*fw);
  } else {
    const std::size_t before = errors.size();
    for (const auto& [key, value] : fw_j.items()) {
      if (auto one = app::parse_fw_config(nlohmann::json{{key, value}}); !one) errors.push_back(one.error().message);
    }
    if (errors.size() == before) errors.push_back(fw.error().message);  // a rule across sections
  }

  if (errors.empty()) {
    if (cfg.run.backend == "sim") {
      cfg.fw.servo.backend = app::ServoBackend::kSim;
      cfg.fw.effector_camera.backend = app::CameraBackend::kSim;
      if (cfg.fw.shelf_camera.backend != app::CameraBackend::kNone)
        cfg.fw.shelf_camera.backend = app::CameraBackend::kSim;
    } else if (cfg.run.backend == "replay") {
      for (auto* cam : {&cfg.fw.effector_camera, &cfg.fw.shelf_camera}) {
        if (cam->backend != app::CameraBackend::kNone) cam->backend = app::CameraBackend::kReplay;
      }
    } else if (cfg.run.backend == "hardware" && cfg.fw.servo.backend == app::ServoBackend::kSim) {
      errors.push_back("servo.backend: \"sim\" with --backend hardware (run.backend)");
    }
  }
  if (!o.sim_result.empty() && cfg.run.backend != "sim") errors.push_back("--sim-result needs --backend sim");
  if (errors.empty()) out.config = std::move(cfg);
  return out;
}

DaemonConfigLoad load_daemon_config(const RunOptions& o) {
  auto j = read_json(o.config_path);
  if (!j) {
    DaemonConfigLoad out;
    out.errors.push_back(j.error().message);
    return out;
  }
  return parse_daemon_config(*j, o);
}

nlohmann::json to_json(const DaemonConfig& c) {
  nlohmann::json j = app::to_json(c.fw);
  j["link"] = to_json(c.link);
  j["calibration"] = calib::to_json(c.calibration);
  j["run"] = {{"backend", c.run.backend},
              {"sim_seed", c.run.sim_seed},
              {"shutdown_timeout_ms", c.run.shutdown_timeout_ms},
              {"telemetry_period_ms", c.run.telemetry_period_ms},
              {"stats_interval_s", c.run.stats_interval_s},
              {"log_level", c.run.log_level},
              {"sim_realtime", c.run.sim_realtime},
              {"sim_reply_latency_ms", c.run.sim_reply_latency_ms},
              {"sim_reply_timeout_ms", c.run.sim_reply_timeout_ms},
              {"exit_when_done", c.run.exit_when_done}};
  return j;
}

int run_daemon(const RunOptions& o) {
  // ---- configuration (all errors: exit 2) ----
  auto loaded = load_daemon_config(o);
  if (!loaded.config) {
    for (const auto& e : loaded.errors) spdlog::error("{}: {}", o.config_path, e);
    return kExitConfig;
  }
  const RunSection run = loaded.config->run;
  const ClientConfig link_cfg = loaded.config->link;
  const calib::ShelfCalibration calibration = loaded.config->calibration;
  app::FwConfig* fw = &loaded.config->fw;
  spdlog::set_level(spdlog::level::from_str(run.log_level));

  // ---- backends (errors: exit 1) ----
  hal::SteadyClock clock;
  const bool need_world = fw->servo.backend == app::ServoBackend::kSim ||
                          fw->effector_camera.backend == app::CameraBackend::kSim ||
                          fw->shelf_camera.backend == app::CameraBackend::kSim;
  std::shared_ptr<sim::SimWorld> world;
  std::int64_t world_offset_us = 0;  // loop clock = world time + offset
  if (need_world) {
    auto scenario = sim::sorting_scenario(static_cast<std::uint64_t>(run.sim_seed));
    if (!scenario) {
      spdlog::error("sim: {}", scenario.error().describe());
      return kExitRuntime;
    }
    auto w = sim::World::create(sim::WorldConfig{}, *scenario);
    if (!w) {
      spdlog::error("sim: {}", w.error().describe());
      return kExitRuntime;
    }
    world = std::make_shared<sim::SimWorld>(std::move(*w));
    world_offset_us = clock.now_us() - world->now_us();
  }
  // Lockstep: everything in the sim backend runs on simulated time (world, loop, cameras);
  // only the link and the daemon's own timers stay on the wall clock.
  const bool lockstep = run.backend == "sim" && !run.sim_realtime;
  hal::LockstepClock sim_clock(world ? world->now_us() : 0);
  if (lockstep) world_offset_us = 0;
  hal::Clock& loop_clock = lockstep ? static_cast<hal::Clock&>(sim_clock) : static_cast<hal::Clock&>(clock);
  std::unique_ptr<hal::ServoOutput> servo;
  if (fw->servo.backend == app::ServoBackend::kSim) {
    servo = std::make_unique<sim::SimServoOutput>(world);
  } else {
    auto s = app::make_hardware_servo(fw->servo, clock);
    if (!s) {
      spdlog::error("servo: {}", s.error().describe());
      return kExitRuntime;
    }
    servo = std::move(*s);
  }
  struct Cam {
    CameraId id;
    std::unique_ptr<hal::Camera> camera;
    std::int64_t offset_us = 0;
  };
  std::vector<Cam> cams;
  for (auto [settings, id] :
       {std::pair{&fw->effector_camera, CameraId::kEffector}, std::pair{&fw->shelf_camera, CameraId::kShelf}}) {
    if (settings->backend == app::CameraBackend::kNone) continue;
    Cam c{id, nullptr, 0};
    if (settings->backend == app::CameraBackend::kSim) {
      c.camera = std::make_unique<sim::SimCamera>(world, id);
      c.offset_us = world_offset_us;
    } else {
      auto cam = app::make_hardware_camera(*settings, clock);
      if (!cam) {
        spdlog::error("camera {}: {}", to_string(id), cam.error().describe());
        return kExitRuntime;
      }
      c.camera = std::move(*cam);
    }
    if (auto applied = c.camera->configure(settings->capture); !applied) {
      spdlog::error("camera {}: {}", to_string(id), applied.error().describe());
      return kExitRuntime;
    }
    cams.push_back(std::move(c));
  }

  // ---- control + link ----
  app::ControlIo io;
  control::TaskController controller(fw->control);
  if (auto s = servo->start(); !s) {
    spdlog::error("servo: {}", s.error().describe());
    return kExitRuntime;
  }
  auto tick = app::ControlTick::create(controller, *servo, io);
  std::unique_ptr<SimLockstep> stepper_driver;  // lockstep only; created with the client below
  if (!tick) {
    spdlog::error("control: {}", tick.error().describe());
    servo->stop();
    return kExitRuntime;
  }

  TaskBridge bridge(calibration);  // used on the link thread only
  std::uint64_t command_seq = 0;
  std::atomic<bool> task_started{false};
  std::atomic<std::int64_t> task_start_loop_us{-1};  // loop clock, first task
  ClientHooks hooks;
  hooks.on_link_change = [&io](bool up) { io.link_up.store(up, std::memory_order_relaxed); };
  hooks.on_task = [&](const TaskUpdate& u) {
    if (bridge.is_current(u.task)) {
      spdlog::info("task {}: re-sent by the host (reconnect); continuing", u.task.task_id);
      return;
    }
    auto t = bridge.set_task(u.task);
    if (!t) {
      spdlog::error("task {} refused: {}", u.task.task_id, t.error().message);
      return;
    }
    app::TaskCommand& cmd = io.commands.back();
    cmd.seq = ++command_seq;
    cmd.kind = app::TaskCommand::Kind::kStart;
    cmd.task = *t;
    io.commands.publish();
    task_started.store(true);
    std::int64_t unset = -1;
    task_start_loop_us.compare_exchange_strong(unset, loop_clock.now_us());
    if (stepper_driver) stepper_driver->on_task();
    spdlog::info("task {} started: \"{}\" ({} groups)", u.task.task_id, u.task.goal.instruction, t->group_count);
  };
  hooks.on_detections = [&](const DetectionUpdate& u) {
    if (stepper_driver) return stepper_driver->on_detections(u, bridge);  // delivered on simulated time
    if (u.msg.camera == CameraId::kEffector) {
      bridge.to_detection_frame(u, io.detections.back());
      io.detections.publish();
    } else if (u.capture_us >= 0) {
      io.similarity.put(app::SimilarityReading{u.msg.goal_similarity, u.capture_us});
    }
  };
  ClientConfig cc = link_cfg;
  cc.now_us = [&clock] { return clock.now_us(); };
  auto client = Client::create(cc, hooks);
  if (!client) {
    spdlog::error("link: {}", client.error().describe());
    servo->stop();
    return kExitConfig;
  }
  if (lockstep) {
    std::vector<SimCameraEntry> entries;
    for (auto& c : cams) {
      const auto& settings = c.id == CameraId::kEffector ? fw->effector_camera : fw->shelf_camera;
      entries.push_back({static_cast<sim::SimCamera*>(c.camera.get()), c.id, settings.capture.fps});
    }
    SimLockstepConfig lc;
    lc.reply_latency_us = run.sim_reply_latency_ms * 1000;
    lc.reply_timeout_wall_us = run.sim_reply_timeout_ms * 1000;
    lc.jpeg_quality = fw->jpeg_quality;
    stepper_driver = std::make_unique<SimLockstep>(world, sim_clock, **client, io, std::move(entries), lc);
    if (auto s = stepper_driver->start(); !s) {
      spdlog::error("sim: {}", s.error().describe());
      servo->stop();
      return kExitRuntime;
    }
  }

  // ---- threads ----
  std::atomic<bool> loop_stop{false};
  std::atomic<bool> world_stop{false};
  std::thread stepper;
  if (stepper_driver) {
    stepper = std::thread([&] { stepper_driver->run(world_stop); });
  } else if (world) {
    // Real-time stepping: the world follows the loop clock (the RT loop sleeps on SteadyClock).
    stepper = std::thread([&] {
      while (!world_stop.load()) {
        world->step_to(clock.now_us() - world_offset_us);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
  }
  app::RtLoop loop(loop_clock, fw->loop);
  std::thread rt([&] {
    const auto report = app::make_thread_realtime(fw->loop);
    spdlog::info("rt loop: {} Hz, {}", fw->loop.rate_hz, report.summary());
    loop.run(**tick, loop_stop);
  });
  (*client)->start();
  std::vector<std::unique_ptr<CaptureThread>> captures;
  int rc = kExitOk;
  for (auto& c : cams) {
    if (stepper_driver) break;  // the stepper captures on simulated time
    auto t = std::make_unique<CaptureThread>(*c.camera, c.id, **client, fw->jpeg_quality, c.offset_us);
    if (auto s = t->start(); !s) {
      spdlog::error("camera {}: {}", to_string(c.id), s.error().describe());
      rc = kExitRuntime;
      break;
    }
    captures.push_back(std::move(t));
  }
  spdlog::info("grasp-fw running: robot '{}' -> {}:{}, {} camera(s), servo {} channels{}", cc.robot_name, cc.host,
               cc.port, stepper_driver ? cams.size() : captures.size(), servo->channel_count(),
               stepper_driver ? fmt::format(", sim lockstep (reply latency {} ms)", run.sim_reply_latency_ms)
                              : std::string(world ? ", sim real time" : ""));

  // ---- main thread: signals, telemetry, stats ----
  boost::asio::io_context main_io;
  boost::asio::signal_set signals(main_io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code& ec, int sig) {
    if (!ec) spdlog::info("signal {}: going to the safe pose, then shutting down", sig);
    main_io.stop();
  });
  boost::asio::steady_timer duration_timer(main_io);
  if (o.duration_s > 0) {
    duration_timer.expires_after(std::chrono::milliseconds(static_cast<std::int64_t>(o.duration_s * 1000)));
    duration_timer.async_wait([&](const boost::system::error_code& ec) {
      if (!ec) spdlog::info("--duration reached: going to the safe pose, then shutting down");
      main_io.stop();
    });
  }
  boost::asio::steady_timer telemetry_timer(main_io);
  control::TickOutput last{};
  std::int64_t last_stats_us = clock.now_us();
  // --exit-when-done: the DONE telemetry goes out with the link's next heartbeat, so stop only
  // once the link has taken it, one period later (the write to finish), or after 2 s at most.
  bool stopping = false;
  int stop_quiet_periods = 0;
  std::int64_t stop_deadline_us = 0;
  std::function<void()> arm_telemetry = [&] {
    telemetry_timer.expires_after(std::chrono::milliseconds(run.telemetry_period_ms));
    telemetry_timer.async_wait([&](const boost::system::error_code& ec) {
      if (ec) return;
      if (stopping) {
        // Taken by the link thread at least one full period ago: its write has finished.
        stop_quiet_periods = (*client)->telemetry_pending() ? 0 : stop_quiet_periods + 1;
        if (stop_quiet_periods >= 2 || clock.now_us() >= stop_deadline_us) {
          main_io.stop();
        } else {
          arm_telemetry();
        }
        return;
      }
      if (io.telemetry.refresh()) {
        const auto& out = io.telemetry.latest();
        if (out.state != last.state)
          spdlog::info("fsm: {} -> {}", control::to_string(last.state), control::to_string(out.state));
        if (out.station != last.station) spdlog::info("fsm: search station {}", out.station);
        if (out.objects_given_up > last.objects_given_up) {
          spdlog::info("fsm: gave up on an object at station {} ({} this task)", out.station, out.objects_given_up);
        }
        last = out;
        proto::TelemetryMsg tm;
        tm.fsm_state = std::string(control::to_string(out.state));
        tm.joint_targets.assign(out.joints.data(), out.joints.data() + out.joints.size());
        tm.loop.ticks = loop.live_ticks();
        tm.loop.overruns = loop.live_overruns();
        tm.placed = out.placed_total;
        tm.has_target = out.has_target;
        if (out.has_target) {
          tm.target_group = out.target.group;
          tm.target_box = out.target.box;
        }
        (*client)->submit_telemetry(tm);
        if (run.exit_when_done && task_started.load() && out.state == control::TaskState::kDone) {
          spdlog::info("task done ({} placed): going to the safe pose, then shutting down", out.placed_total);
          stopping = true;
          stop_deadline_us = clock.now_us() + 2'000'000;
          arm_telemetry();
          return;
        }
        const std::int64_t started = task_start_loop_us.load();
        if (o.task_time_limit_s > 0 && started >= 0 && out.state != control::TaskState::kDone &&
            static_cast<double>(loop_clock.now_us() - started) * 1e-6 > o.task_time_limit_s) {
          spdlog::warn(
              "task not done after {:.0f} s (--task-time-limit; {} placed): going to the safe pose, then "
              "shutting down",
              o.task_time_limit_s, out.placed_total);
          main_io.stop();
          return;
        }
      }
      const std::int64_t now = clock.now_us();
      if (run.stats_interval_s > 0 && now - last_stats_us >= run.stats_interval_s * 1'000'000) {
        last_stats_us = now;
        const auto s = (*client)->stats();
        spdlog::info(
            "stats: link {} ({} sessions), frames {} sent / {} dropped, {} detections, loop {} ticks / {} overruns",
            (*client)->status().up ? "up" : "down", s.sessions, s.frames_sent, s.frames_dropped, s.detections_received,
            loop.live_ticks(), loop.live_overruns());
      }
      arm_telemetry();
    });
  };
  arm_telemetry();
  if (rc == kExitOk) main_io.run();

  // ---- shutdown: safe pose first ----
  io.external_fault.store(static_cast<std::uint8_t>(control::FaultCode::kShutdown), std::memory_order_relaxed);
  if (stepper_driver) stepper_driver->release();  // simulated time must go on without the host
  const std::int64_t deadline = clock.now_us() + run.shutdown_timeout_ms * 1000;
  // Reached = the FSM commands the safe pose and the slew-limited command has stopped moving
  // (the claw may legitimately stay closed on a carried object: safe_pose_keeps_claw).
  bool safe_reached = false;
  std::optional<control::JointVector> previous;
  while (clock.now_us() < deadline && !safe_reached) {
    if (io.telemetry.refresh()) {
      const auto& out = io.telemetry.latest();
      if (out.has(control::kFlagSafePose)) {
        safe_reached = previous && (out.joints - *previous).cwiseAbs().maxCoeff() < 1e-9;
        previous = out.joints;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  spdlog::info("{}", safe_reached ? "safe pose reached" : "safe pose not confirmed within run.shutdown_timeout_ms");
  loop_stop.store(true);
  if (stepper_driver) {
    // The loop sleeps on simulated time: closing the clock wakes it (and the stepper) for good.
    world_stop.store(true);
    sim_clock.close();
    if (stepper.joinable()) stepper.join();
  }
  rt.join();
  captures.clear();
  (*client)->stop();
  servo->stop();
  world_stop.store(true);
  if (world) world->close();
  if (stepper.joinable()) stepper.join();
  const auto& st = loop.stats();
  if (stepper_driver) {
    const auto ls = stepper_driver->stats();
    spdlog::info("sim lockstep: {:.1f} s simulated, {} frames sent, {} replies, {} abandoned, trajectory hash {}",
                 static_cast<double>(ls.sim_time_us) * 1e-6, ls.frames_sent, ls.replies_delivered, ls.frames_abandoned,
                 stepper_driver->trajectory_hash());
  }
  if (!o.sim_result.empty() && world) {
    const std::uint64_t h = stepper_driver ? stepper_driver->trajectory_hash() : 0;
    const auto cps = stepper_driver ? stepper_driver->checkpoints() : std::vector<std::uint64_t>{};
    if (auto s = write_sim_result(*world, o.sim_result, h, cps, world->now_us()); !s) {
      spdlog::error("{}", s.error().describe());
      if (rc == kExitOk) rc = kExitRuntime;
    } else {
      spdlog::info("sim ground truth written to {}", o.sim_result);
    }
  }
  spdlog::info("grasp-fw stopped: {} ticks, {} overruns", st.ticks, st.overruns);
  return rc;
}

}  // namespace grasp::link
