// run_daemon's backends (the world, the clocks, the servo, the cameras), the capture thread
// and the sim's ground truth at exit (daemon_parts.hpp).
#include <chrono>
#include <cstdio>
#include <fstream>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "daemon_parts.hpp"
#include "grasp/app/backends.hpp"
#include "grasp/app/sim_lockstep.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::app::detail {
namespace {

// The sorting scenario of run.sim_seed; the loop clock starts at the world's time.
int make_world(const RunSection& run, DaemonBackends& b) {
  auto scenario = sim::sorting_scenario(static_cast<std::uint64_t>(run.sim_seed));
  if (!scenario) {
    spdlog::error("sim: {}", scenario.error().describe());
    return kExitRuntime;
  }
  sim::WorldConfig cfg;
  auto physics = sim::parse_physics(run.sim_physics);
  if (!physics) {
    spdlog::error("sim: run.sim_{}", physics.error().message);
    return kExitRuntime;
  }
  cfg.physics = *physics;
  auto w = sim::World::create(cfg, *scenario);
  if (!w) {
    spdlog::error("sim: {}", w.error().describe());
    return kExitRuntime;
  }
  b.world = std::make_shared<sim::SimWorld>(std::move(*w));
  b.world_offset_us = b.clock.now_us() - b.world->now_us();
  return kExitOk;
}

int make_servo(const FwConfig& fw, DaemonBackends& b) {
  if (fw.servo.backend == ServoBackend::kSim) {
    b.servo = std::make_unique<sim::SimServoOutput>(b.world);
    return kExitOk;
  }
  auto s = make_hardware_servo(fw.servo, b.clock);
  if (!s) {
    spdlog::error("servo: {}", s.error().describe());
    return kExitRuntime;
  }
  b.servo = std::move(*s);
  return kExitOk;
}

// The hardware cameras are opened together first (open_hardware_cameras, as `probe` does), so
// the libcamera ones share one CameraManager and one device is never opened twice.
int make_cameras(const FwConfig& fw, DaemonBackends& b) {
  std::vector<OpenedCamera> opened = open_hardware_cameras(fw, b.clock);
  bool all_opened = true;
  for (auto& o : opened) {
    if (!o.camera) spdlog::error("{}", o.camera.error().describe());
    all_opened = all_opened && o.camera.ok();
  }
  if (!all_opened) return kExitRuntime;
  auto next_opened = opened.begin();
  for (auto [settings, id] :
       {std::pair{&fw.effector_camera, CameraId::kEffector}, std::pair{&fw.shelf_camera, CameraId::kShelf}}) {
    if (settings->backend == CameraBackend::kNone) continue;
    DaemonCamera c{id, nullptr, 0};
    if (settings->backend == CameraBackend::kSim) {
      c.camera = std::make_unique<sim::SimCamera>(b.world, id);
      c.offset_us = b.world_offset_us;
    } else {
      c.camera = std::move(*(next_opened++)->camera);
    }
    if (auto applied = c.camera->configure(settings->capture); !applied) {
      spdlog::error("camera {}: {}", to_string(id), applied.error().describe());
      return kExitRuntime;
    }
    b.cams.push_back(std::move(c));
  }
  return kExitOk;
}

}  // namespace

int build_backends(const DaemonConfig& config, DaemonBackends& b) {
  const FwConfig& fw = config.fw;
  const bool need_world = fw.servo.backend == ServoBackend::kSim || fw.effector_camera.backend == CameraBackend::kSim ||
                          fw.shelf_camera.backend == CameraBackend::kSim;
  if (need_world) {
    if (const int rc = make_world(config.run, b); rc != kExitOk) return rc;
  }
  b.lockstep = config.run.backend == "sim" && !config.run.sim_realtime;
  b.sim_clock = std::make_unique<hal::LockstepClock>(b.world ? b.world->now_us() : 0);
  if (b.lockstep) b.world_offset_us = 0;
  b.loop_clock = b.lockstep ? static_cast<hal::Clock*>(b.sim_clock.get()) : static_cast<hal::Clock*>(&b.clock);
  if (const int rc = make_servo(fw, b); rc != kExitOk) return rc;
  return make_cameras(fw, b);
}

Status CaptureThread::start() {
  auto enc = image::JpegEncoder::create(quality_);
  if (!enc) return enc.error();
  encoder_ = std::move(*enc);
  if (auto s = cam_.start(); !s) return s;
  thread_ = std::thread([this] { run(); });
  return {};
}

void CaptureThread::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  cam_.stop();
}

void CaptureThread::run() {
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

}  // namespace grasp::app::detail
