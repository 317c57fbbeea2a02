#include "grasp/experiments/firmware_loop.hpp"

namespace grasp::experiments {

FirmwareLoop::FirmwareLoop(const control::ControlConfig& config, hal::ServoOutput& servo,
                           calib::ShelfCalibration calibration)
    : servo_(servo), controller_(config), bridge_(std::move(calibration)), clock_(0), loop_(clock_, app::LoopConfig{}) {
  io_.link_up.store(true, std::memory_order_relaxed);
  // The loop's sleep is where simulated time moves: the stepper brings the world to the deadline.
  clock_.set_on_sleep([this](std::int64_t, std::int64_t to_us) {
    if (stepper_ != nullptr && stepper_status_) stepper_status_ = (*stepper_)(to_us);
  });
}

FirmwareLoop::~FirmwareLoop() { servo_.stop(); }

Result<std::unique_ptr<FirmwareLoop>> FirmwareLoop::create(const control::ControlConfig& config,
                                                           hal::ServoOutput& servo,
                                                           calib::ShelfCalibration calibration) {
  std::unique_ptr<FirmwareLoop> loop(new FirmwareLoop(config, servo, std::move(calibration)));
  auto tick = app::ControlTick::create(loop->controller_, servo, loop->io_);
  if (!tick) return tick.error();
  loop->tick_ = std::move(*tick);
  if (auto s = servo.start(); !s) return s.error();
  return loop;
}

void FirmwareLoop::command_start(const control::Task& task) {
  app::TaskCommand& cmd = io_.commands.back();
  cmd.seq = ++command_seq_;
  cmd.kind = app::TaskCommand::Kind::kStart;
  cmd.task = task;
  io_.commands.publish();
}

Status FirmwareLoop::start_task(const proto::TaskMsg& msg) {
  auto t = bridge_.set_task(msg);
  if (!t) return t.error();
  command_start(*t);
  return {};
}

void FirmwareLoop::start_task(const control::Task& task, std::vector<std::string> queries) {
  bridge_.set_queries(std::move(queries));
  command_start(task);
}

void FirmwareLoop::deliver(const link::DetectionUpdate& reply) {
  bridge_.publish(reply, io_);
  if (reply.msg.camera == CameraId::kEffector) bridge_.to_detection_frame(reply, last_detections_);
}

Status FirmwareLoop::tick(const Stepper& stepper) {
  stepper_ = &stepper;
  stepper_status_ = {};
  loop_.run(*tick_, never_stop_, 1);
  stepper_ = nullptr;
  return stepper_status_;
}

}  // namespace grasp::experiments
