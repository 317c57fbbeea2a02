#pragma once
// `grasp-fw run --backend sim` without --realtime: the simulated world, the RT loop and the
// cameras run in lockstep on a LockstepClock, faster than real time, while frames and replies
// still go over the real TCP link to a real grasp-host.
//
// One stepper thread (run()) owns simulated time. Each time the RT loop sleeps until deadline d:
//   1. before the first task has arrived, time stands still (the world waits for the host);
//   2. at the current time t, each camera with nothing in flight and a capture due renders a
//      frame (SimCamera::capture_now), JPEG-encodes it and submits it to the link;
//   3. it waits (wall clock, bounded) until every reply due by d (capture + reply_latency) is in
//      (ReplyGate), then hands those replies to the loop's mailboxes;
//   4. it steps the world to d and advances the clock, which wakes the loop for its tick.
// The link thread only converts replies (on_detections) and wakes the stepper. So the loop sees
// every reply exactly reply_latency after its frame was captured, and with a deterministic host
// a run is deterministic from the seed (trajectory_hash()). If the host stops answering, a frame
// is abandoned after reply_timeout_wall_us and time goes on: the FSM sees stale data and holds.
//
// Threads: run() on the stepper thread; on_detections/on_task on the link thread; release(),
// stats() and trajectory_hash() from any thread.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "grasp/app/bridge.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/app/reply_gate.hpp"
#include "grasp/control/types.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/link/client.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/sim/sim_hal.hpp"

namespace grasp::app {

struct SimLockstepConfig {
  std::int64_t reply_latency_us = 100'000;         // simulated: capture -> reply seen by the loop
  std::int64_t reply_timeout_wall_us = 2'000'000;  // real time to wait for a reply before abandoning its frame
  int jpeg_quality = 80;
};

struct SimCameraEntry {
  sim::SimCamera* camera = nullptr;  // configured; started by SimLockstep::start
  CameraId id = CameraId::kEffector;
  double fps = 15.0;
};

struct SimLockstepStats {
  std::uint64_t frames_sent = 0;
  std::uint64_t replies_delivered = 0;
  std::uint64_t frames_abandoned = 0;  // no reply within reply_timeout_wall_us
  std::uint64_t encode_errors = 0;
  std::int64_t sim_time_us = 0;
};

class SimLockstep {
 public:
  SimLockstep(std::shared_ptr<sim::SimWorld> world, hal::LockstepClock& clock, link::Client& client, app::ControlIo& io,
              std::vector<SimCameraEntry> cameras, SimLockstepConfig config);

  Status start();  // encoders + cameras

  // Stepper thread; returns when stop is set or the clock is closed.
  void run(const std::atomic<bool>& stop);

  // Link thread. `bridge` converts effector detections with the current task's group map.
  void on_detections(const link::DetectionUpdate& update, const TaskBridge& bridge);
  void on_task();  // a task was handed to the loop: time may start

  // Any thread: stop waiting for the host (shutdown: the FSM must reach the safe pose with or
  // without replies), and wake the stepper.
  void release();

  [[nodiscard]] SimLockstepStats stats() const;
  [[nodiscard]] std::uint64_t trajectory_hash() const noexcept { return hash_.load(std::memory_order_relaxed); }
  // The trajectory hash at every kCheckpointUs of simulated time (from time 0, when the world
  // starts moving with the first task). The end of a run depends on wall-clock events (a signal,
  // a time limit checked by the daemon), so two runs are compared on their common checkpoints.
  static constexpr std::int64_t kCheckpointUs = 10'000'000;
  static constexpr std::size_t kMaxCheckpoints = 100'000;
  [[nodiscard]] std::vector<std::uint64_t> checkpoints() const;

 private:
  struct Reply {
    control::DetectionFrame detections;
    double similarity = 0.0;
  };
  void capture_due(std::int64_t t_us);
  bool wait_for_replies(std::int64_t until_us, const std::atomic<bool>& stop);

  std::shared_ptr<sim::SimWorld> world_;
  hal::LockstepClock& clock_;
  link::Client& client_;
  app::ControlIo& io_;
  std::vector<SimCameraEntry> cameras_;
  std::vector<std::int64_t> next_capture_us_;
  std::vector<std::unique_ptr<image::JpegEncoder>> encoders_;
  SimLockstepConfig cfg_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  ReplyGate<Reply> gate_;
  bool task_seen_ = false;
  bool released_ = false;
  SimLockstepStats stats_;
  std::atomic<std::uint64_t> hash_{0xCBF29CE484222325ULL};
  std::vector<std::uint64_t> checkpoints_;  // under mu_
};

}  // namespace grasp::app
