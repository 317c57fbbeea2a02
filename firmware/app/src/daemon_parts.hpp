#pragma once
// run_daemon's pieces (private to firmware/app/src): the backends it builds from the config
// (daemon_backends.cpp), the per-camera capture thread and the sim's ground truth at exit.
// daemon.cpp wires the loop and the link over them and runs them.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "grasp/app/daemon.hpp"
#include "grasp/hal/camera.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/link/client.hpp"
#include "grasp/sim/sim_hal.hpp"

namespace grasp::app::detail {

struct DaemonCamera {
  CameraId id;
  std::unique_ptr<hal::Camera> camera;
  std::int64_t offset_us = 0;
};

// Everything run_daemon talks to: clocks, the simulated world (sim backends), the servo and the
// cameras (configured, not started).
struct DaemonBackends {
  hal::SteadyClock clock;
  std::shared_ptr<sim::SimWorld> world;
  std::int64_t world_offset_us = 0;  // loop clock = world time + offset
  // Lockstep: everything in the sim backend runs on simulated time (world, loop, cameras);
  // only the link and the daemon's own timers stay on the wall clock.
  bool lockstep = false;
  std::unique_ptr<hal::LockstepClock> sim_clock;
  hal::Clock* loop_clock = nullptr;  // sim_clock in lockstep, else clock
  std::unique_ptr<hal::ServoOutput> servo;
  std::vector<DaemonCamera> cams;
};

// Builds `b` from the config; errors are logged. Returns kExitOk or kExitRuntime.
int build_backends(const DaemonConfig& config, DaemonBackends& b);

// One camera's capture/encode thread: frames -> JPEG -> the link's latest-wins slot.
class CaptureThread {
 public:
  CaptureThread(hal::Camera& cam, CameraId id, link::Client& client, int quality, std::int64_t clock_offset_us)
      : cam_(cam), id_(id), client_(client), quality_(quality), offset_us_(clock_offset_us) {}
  ~CaptureThread() { stop(); }

  Status start();
  void stop();
  [[nodiscard]] std::uint64_t errors() const { return errors_.load(); }

 private:
  void run();

  hal::Camera& cam_;
  CameraId id_;
  link::Client& client_;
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
                        const std::vector<std::uint64_t>& checkpoints, std::int64_t sim_time_us);

}  // namespace grasp::app::detail
