#pragma once
// The firmware's own control loop, driven tick by tick on simulated time from one thread: the
// same app::ControlTick that grasp-fw runs on the Pi (mailboxes -> control::TaskController::step
// -> pulses rounded and clamped by app::to_pulse_us -> hal::ServoOutput), scheduled by the same
// app::RtLoop, but on a hal::ManualClock.
//
//   tick(stepper): the RtLoop sleeps to its next deadline d; the ManualClock's sleep calls
//                  stepper(d), which moves the world to d and delivers the replies due by then
//                  (deliver()); then ControlTick reads, updates and writes at d.
// That is SimLockstep's order (world to d, replies in, the loop wakes at d) without its second
// thread, so an episode stays deterministic and single-threaded.
//
// Tasks and replies go in the way the link thread hands them over: the TaskBridge turns a
// TaskMsg into the control task and a TaskCommand starts it on the next tick; replies go through
// TaskBridge::publish into ControlIo's mailboxes. Link up, no external fault.
//
// Lifecycle: create (starts the servo; the servo backend must outlive the loop) -> start_task ->
// tick ... -> destroy (stops the servo). Not thread-safe: one loop per episode.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grasp/app/bridge.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/app/rt_loop.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/control/config.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/link/client.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::experiments {

class FirmwareLoop {
 public:
  // Moves simulated time to deadline_us (the world, the emulated host) before the tick at it.
  using Stepper = std::function<Status(std::int64_t deadline_us)>;

  // Errors: the servo has another channel count than the config's arm, or it does not start.
  static Result<std::unique_ptr<FirmwareLoop>> create(const control::ControlConfig& config, hal::ServoOutput& servo,
                                                      calib::ShelfCalibration calibration = {});
  ~FirmwareLoop();
  FirmwareLoop(const FirmwareLoop&) = delete;
  FirmwareLoop& operator=(const FirmwareLoop&) = delete;

  // A task from the host: built by the bridge (place slots through the calibration), started by
  // the next tick. Errors are the bridge's.
  Status start_task(const proto::TaskMsg& msg);
  // A task built by the caller, with its group queries (a grasp-and-lift trial has no goal
  // region to place into); started by the next tick.
  void start_task(const control::Task& task, std::vector<std::string> queries);

  // A reply from the host, as the link thread hands it to the loop (TaskBridge::publish).
  void deliver(const link::DetectionUpdate& reply);

  // One loop tick at the next deadline, stepper first. Returns the stepper's error, if any (the
  // tick has then still run, on whatever the stepper delivered).
  Status tick(const Stepper& stepper);

  [[nodiscard]] std::int64_t now_us() noexcept { return clock_.now_us(); }
  [[nodiscard]] std::int64_t period_us() const noexcept { return loop_.period_us(); }
  [[nodiscard]] const control::TickOutput& output() const noexcept { return tick_->last_output(); }
  [[nodiscard]] control::TaskState state() const noexcept { return controller_.state(); }
  [[nodiscard]] const std::vector<std::string>& queries() const noexcept { return bridge_.queries(); }
  // The effector detections delivered last (what the controller's current frame is).
  [[nodiscard]] const control::DetectionFrame& last_detections() const noexcept { return last_detections_; }
  [[nodiscard]] std::uint64_t servo_errors() const noexcept { return tick_->servo_errors(); }

 private:
  FirmwareLoop(const control::ControlConfig& config, hal::ServoOutput& servo, calib::ShelfCalibration calibration);
  void command_start(const control::Task& task);

  hal::ServoOutput& servo_;
  control::TaskController controller_;
  app::TaskBridge bridge_;
  app::ControlIo io_;
  hal::ManualClock clock_;
  app::RtLoop loop_;
  std::unique_ptr<app::ControlTick> tick_;
  const Stepper* stepper_ = nullptr;  // set during tick()
  Status stepper_status_;
  std::uint64_t command_seq_ = 0;
  control::DetectionFrame last_detections_;
  std::atomic<bool> never_stop_{false};
};

}  // namespace grasp::experiments
