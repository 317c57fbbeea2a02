#include "grasp/app/control_tick.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::app {

std::uint16_t to_pulse_us(double pulse_us) noexcept {
  if (!std::isfinite(pulse_us)) return 0;
  const double c = std::clamp(pulse_us, static_cast<double>(hal::kMinPulseUs), static_cast<double>(hal::kMaxPulseUs));
  return static_cast<std::uint16_t>(std::lround(c));
}

namespace {

control::ArmConfig scaled_slew(control::ArmConfig cfg, double fraction) {
  for (auto& j : cfg.joints) j.slew_per_tick *= fraction;
  return cfg;
}

}  // namespace

ControlTick::ControlTick(control::TaskController& controller, hal::ServoOutput& servo, ControlIo& io,
                         const StartRamp& ramp)
    : controller_(controller),
      servo_(servo),
      io_(io),
      ramp_arm_(scaled_slew(controller.arm().config(), ramp.rate_fraction)),
      ramp_pose_(controller.arm().clamp_to_limits(ramp.from, controller.arm().home_pose())) {
  ramping_.store(ramp.enabled, std::memory_order_relaxed);
}

Result<std::unique_ptr<ControlTick>> ControlTick::create(control::TaskController& controller, hal::ServoOutput& servo,
                                                         ControlIo& io, const StartRamp& ramp) {
  if (ramp.enabled && !(ramp.rate_fraction > 0.0 && ramp.rate_fraction <= 1.0)) {
    return make_error(ErrorCode::kInvalidArgument, "control tick: the start ramp's rate fraction must be in (0, 1]");
  }
  const auto actuators = controller.arm().actuator_count();
  if (servo.channel_count() != actuators) {
    return make_error(ErrorCode::kInvalidArgument, "control tick: the arm has " + std::to_string(actuators) +
                                                       " actuators but the servo backend has " +
                                                       std::to_string(servo.channel_count()) + " channels");
  }
  return std::unique_ptr<ControlTick>(new ControlTick(controller, servo, io, ramp));
}

void ControlTick::read(const TickInfo& info) noexcept {
  in_.now_us = info.wake_us;
  if (io_.detections.refresh()) in_.detections = io_.detections.latest();
  if (io_.similarity.refresh()) {
    const SimilarityReading& s = io_.similarity.latest();
    in_.has_similarity = s.measured_us >= 0;
    in_.similarity = s.value;
    in_.similarity_us = s.measured_us;
  }
  in_.link_up = io_.link_up.load(std::memory_order_relaxed);
  const auto ext = static_cast<control::FaultCode>(io_.external_fault.load(std::memory_order_relaxed));
  in_.fault =
      ext != control::FaultCode::kNone ? ext : (servo_fault_ ? control::FaultCode::kServo : control::FaultCode::kNone);

  if (ramping_.load(std::memory_order_relaxed)) {
    if (in_.fault == control::FaultCode::kNone) return;  // task commands wait for the end of the ramp
    ramping_.store(false, std::memory_order_relaxed);
    handover_ = true;
    in_.has_feedback = true;
    in_.feedback = ramp_pose_;
  }
  read_command(info, ext);
}

void ControlTick::read_command(const TickInfo& info, control::FaultCode ext) noexcept {
  if (io_.commands.refresh()) {
    const TaskCommand& cmd = io_.commands.latest();
    if (cmd.seq != applied_command_seq_) {
      applied_command_seq_ = cmd.seq;
      switch (cmd.kind) {
        case TaskCommand::Kind::kStart:
          (void)controller_.start(cmd.task, info.wake_us);
          break;
        case TaskCommand::Kind::kStop:
          controller_.stop();
          break;
        case TaskCommand::Kind::kClearFault:
          servo_fault_ = false;
          in_.fault = ext;
          (void)controller_.clear_fault();
          break;
        case TaskCommand::Kind::kNone:
          break;
      }
    }
  }
}

void ControlTick::ramp_step() noexcept {
  const control::ArmModel& arm = controller_.arm();
  const std::uint64_t n = ramp_ticks_.load(std::memory_order_relaxed);
  // The first tick commands the start pose itself: that is where the arm is taken to be.
  if (n > 0) {
    // The claw moves last: an object held when the pose was saved is not dropped on the way.
    control::JointVector target = arm.home_pose();
    constexpr int kClaw = control::idx(control::Joint::kClaw);
    control::JointVector rest = ramp_pose_ - target;
    rest[kClaw] = 0.0;
    if (rest.cwiseAbs().maxCoeff() > 0.0) target[kClaw] = ramp_pose_[kClaw];
    ramp_pose_ = ramp_arm_.slew_toward(ramp_pose_, target);
  }
  ramp_ticks_.store(n + 1, std::memory_order_relaxed);
  out_ = control::TickOutput{};
  out_.joints = ramp_pose_;
  out_.pulses_us = arm.joints_to_pulses_us(ramp_pose_);
  out_.actuator_count = arm.actuator_count();
  if (ramp_pose_ == arm.home_pose()) {
    // At home: the controller starts there on the next tick, as it would without a ramp.
    ramping_.store(false, std::memory_order_relaxed);
    handover_ = true;
    in_.has_feedback = true;
    in_.feedback = ramp_pose_;
  }
}

void ControlTick::update(const TickInfo&) noexcept {
  if (ramping_.load(std::memory_order_relaxed)) return ramp_step();
  out_ = controller_.step(in_);
  if (handover_) {
    handover_ = false;
    in_.has_feedback = false;
  }
}

void ControlTick::write(const TickInfo&) noexcept {
  const std::size_t n = std::min<std::size_t>(out_.actuator_count, pulses_.size());
  for (std::size_t i = 0; i < n; ++i) pulses_[i] = to_pulse_us(out_.pulses_us[i]);
  const ErrorCode rc = servo_.write_pulses_us(std::span<const std::uint16_t>(pulses_.data(), n));
  if (rc != ErrorCode::kOk) {
    ++servo_errors_;
    servo_fault_ = true;
  }
  io_.telemetry.back() = out_;
  io_.telemetry.publish();
}

}  // namespace grasp::app
