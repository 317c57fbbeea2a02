#pragma once
// The glue the RT loop runs on the Pi: mailboxes -> TaskController::step -> arm mixing ->
// ServoOutput::write_pulses_us.
//
// Lifecycle: build ControlIo (shared with the link thread), the TaskController and a started
// ServoOutput; ControlTick::create(...) checks that the servo has the arm's actuator count;
// hand the ControlTick to RtLoop::run. Other threads talk to the loop only through ControlIo:
// latest-wins boxes (one writer thread each) and atomics, so the loop never blocks.
//
// read():   takes the newest detections / similarity / task command, link and fault flags.
// update(): TaskController::step (pure, RT-safe).
// write():  pulses rounded to µs and written to the servo; a servo error raises
//           FaultCode::kServo on the next tick (FAULT -> safe pose). Publishes telemetry.
//
// Start ramp (StartRamp, optional): the servos report no position, so the first pulses decide
// where the arm goes at full servo speed. With a ramp the first tick commands `from` (the saved
// pose, or neutral_pose() when unknown) and every tick moves toward home by at most
// rate_fraction x each joint's slew limit, the claw last (it keeps what it held until the rest
// of the arm is home). The controller is not stepped and task commands wait
// until home is reached; then the controller takes over exactly as without a ramp (commanded =
// home, IDLE). A fault input during the ramp (shutdown, e-stop) hands over at once, seeded with
// the ramp's pose, so the move to the safe pose starts from where the arm is.
// Without a ramp (the default: the experiments) the controller starts at home on the first tick.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "grasp/app/rt_loop.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/hal/latest_box.hpp"
#include "grasp/hal/servo.hpp"

namespace grasp::app {

struct TaskCommand {
  enum class Kind : std::uint8_t { kNone = 0, kStart, kStop, kClearFault };
  std::uint64_t seq = 0;  // a command is applied once, when seq changes
  Kind kind = Kind::kNone;
  control::Task task{};
};

struct SimilarityReading {
  double value = 0.0;
  std::int64_t measured_us = -1;  // loop clock; < 0 = none yet
};

// Shared between the loop thread (reader of the inputs, writer of telemetry) and the link
// thread (writer of the inputs, reader of telemetry).
struct ControlIo {
  hal::LatestBox<control::DetectionFrame> detections;
  hal::LatestBox<SimilarityReading> similarity;
  hal::LatestBox<TaskCommand> commands;
  hal::LatestBox<control::TickOutput> telemetry;
  std::atomic<bool> link_up{false};
  std::atomic<std::uint8_t> external_fault{0};  // a control::FaultCode (e-stop, shutdown)
};

struct StartRamp {
  bool enabled = false;
  control::JointVector from = control::JointVector::Zero();  // clamped to the joint limits
  double rate_fraction = 1.0;                                // (0, 1] of each joint's slew_per_tick
};

class ControlTick final : public TickTask {
 public:
  static Result<std::unique_ptr<ControlTick>> create(control::TaskController& controller, hal::ServoOutput& servo,
                                                     ControlIo& io, const StartRamp& ramp = {});

  void read(const TickInfo& info) noexcept override;
  void update(const TickInfo& info) noexcept override;
  void write(const TickInfo& info) noexcept override;

  [[nodiscard]] const control::TickOutput& last_output() const noexcept { return out_; }
  [[nodiscard]] std::uint64_t servo_errors() const noexcept { return servo_errors_; }
  // Any thread: true while the start ramp runs; ramp_ticks() is how many ticks it took so far.
  [[nodiscard]] bool ramping() const noexcept { return ramping_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t ramp_ticks() const noexcept { return ramp_ticks_.load(std::memory_order_relaxed); }

 private:
  ControlTick(control::TaskController& controller, hal::ServoOutput& servo, ControlIo& io, const StartRamp& ramp);
  void read_command(const TickInfo& info, control::FaultCode ext) noexcept;
  void ramp_step() noexcept;

  control::TaskController& controller_;
  hal::ServoOutput& servo_;
  ControlIo& io_;
  control::TickInput in_{};
  control::TickOutput out_{};
  std::array<std::uint16_t, control::kMaxActuators> pulses_{};
  std::uint64_t applied_command_seq_ = 0;
  bool servo_fault_ = false;
  std::uint64_t servo_errors_ = 0;
  control::ArmModel ramp_arm_;  // the arm with the ramp's slew limits
  control::JointVector ramp_pose_ = control::JointVector::Zero();
  bool handover_ = false;  // the next update() steps the controller for the first time
  std::atomic<bool> ramping_{false};
  std::atomic<std::uint64_t> ramp_ticks_{0};
};

// Rounds and clamps one pulse to the servo range (NaN -> 0, i.e. no pulse).
[[nodiscard]] std::uint16_t to_pulse_us(double pulse_us) noexcept;

}  // namespace grasp::app
