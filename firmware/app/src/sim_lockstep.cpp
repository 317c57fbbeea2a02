#include "grasp/app/sim_lockstep.hpp"

#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

namespace grasp::app {
namespace {

std::uint64_t fold(std::uint64_t h, std::uint64_t v) noexcept {
  h ^= v + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
  return h;
}

}  // namespace

SimLockstep::SimLockstep(std::shared_ptr<sim::SimWorld> world, hal::LockstepClock& clock, link::Client& client,
                         app::ControlIo& io, std::vector<SimCameraEntry> cameras, SimLockstepConfig config)
    : world_(std::move(world)),
      clock_(clock),
      client_(client),
      io_(io),
      cameras_(std::move(cameras)),
      cfg_(config),
      gate_(config.reply_latency_us) {}

Status SimLockstep::start() {
  const std::int64_t t0 = clock_.now_us();
  for (const auto& c : cameras_) {
    if (c.camera == nullptr || !(c.fps > 0.0)) {
      return make_error(ErrorCode::kInvalidArgument,
                        "sim lockstep: camera " + std::string(to_string(c.id)) + " is not configured");
    }
    auto enc = image::JpegEncoder::create(cfg_.jpeg_quality);
    if (!enc) return enc.error();
    encoders_.push_back(std::move(*enc));
    if (auto s = c.camera->start(); !s) return s;
    next_capture_us_.push_back(t0);
  }
  return {};
}

void SimLockstep::on_task() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    task_seen_ = true;
  }
  cv_.notify_all();
}

void SimLockstep::release() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = true;
  }
  cv_.notify_all();
}

void SimLockstep::on_detections(const link::DetectionUpdate& u, const TaskBridge& bridge) {
  Reply r;
  if (u.msg.camera == CameraId::kEffector) {
    bridge.to_detection_frame(u, r.detections);
  } else {
    r.similarity = u.msg.goal_similarity;
  }
  bool taken = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    taken = gate_.on_reply(u.msg.camera, u.capture_us, r);
  }
  if (taken) cv_.notify_all();
}

SimLockstepStats SimLockstep::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  SimLockstepStats s = stats_;
  s.frames_abandoned = gate_.abandoned();
  return s;
}

std::vector<std::uint64_t> SimLockstep::checkpoints() const {
  std::lock_guard<std::mutex> lock(mu_);
  return checkpoints_;
}

void SimLockstep::capture_due(std::int64_t t_us) {
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    const SimCameraEntry& c = cameras_[i];
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (gate_.in_flight(c.id) || t_us < next_capture_us_[i]) continue;
    }
    const auto period_us = static_cast<std::int64_t>(std::llround(1e6 / c.fps));
    next_capture_us_[i] = t_us + period_us;
    auto frame = c.camera->capture_now();
    if (!frame) {
      spdlog::warn("sim camera {}: {}", to_string(c.id), frame.error().describe());
      continue;
    }
    auto jpeg = encoders_[i]->encode(hal::image_view(*frame));
    const auto capture_us = static_cast<std::int64_t>(frame->capture_time_us);
    if (!jpeg) {
      c.camera->release(*frame);
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.encode_errors;
      continue;
    }
    {
      // In flight before it is sent: on loopback the reply can beat submit_frame's return.
      std::lock_guard<std::mutex> lock(mu_);
      gate_.on_capture(c.id, capture_us);
    }
    // Refused while the link is down: then nothing is in flight and time goes on.
    const bool sent = client_.submit_frame(c.id, capture_us, static_cast<std::uint16_t>(frame->width),
                                           static_cast<std::uint16_t>(frame->height), *jpeg);
    c.camera->release(*frame);
    std::lock_guard<std::mutex> lock(mu_);
    if (sent) {
      ++stats_.frames_sent;
    } else {
      gate_.cancel(c.id);
    }
  }
}

bool SimLockstep::wait_for_replies(std::int64_t until_us, const std::atomic<bool>& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::microseconds(cfg_.reply_timeout_wall_us);
  const bool ok =
      cv_.wait_until(lock, deadline, [&] { return released_ || stop.load() || !gate_.must_wait(until_us); });
  if (!ok) {
    const int n = gate_.abandon_overdue(until_us);
    spdlog::warn("sim lockstep: no reply from the host within {} ms for {} frame(s); going on without",
                 cfg_.reply_timeout_wall_us / 1000, n);
  } else if (released_ || stop.load()) {
    gate_.abandon_overdue(until_us);
  }
  return ok;
}

void SimLockstep::run(const std::atomic<bool>& stop) {
  while (!stop.load()) {
    const std::int64_t d = clock_.wait_for_sleeper();
    if (d < 0) return;
    {
      // Before the first task the world stands still: the host has not said what to do yet.
      std::unique_lock<std::mutex> lock(mu_);
      if (!task_seen_ && !released_) {
        cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return task_seen_ || released_ || stop.load(); });
        if (!task_seen_ && !released_) continue;
      }
    }
    capture_due(clock_.now_us());
    wait_for_replies(d, stop);
    {
      std::lock_guard<std::mutex> lock(mu_);
      gate_.deliver_due(d, [&](CameraId cam, std::int64_t capture_us, Reply& r) {
        ++stats_.replies_delivered;
        if (cam == CameraId::kEffector) {
          io_.detections.back() = r.detections;
          io_.detections.publish();
        } else {
          io_.similarity.put(app::SimilarityReading{r.similarity, capture_us});
        }
      });
      stats_.sim_time_us = d;
    }
    const std::int64_t before = clock_.now_us();
    world_->step_to(d);
    const std::uint64_t h =
        fold(hash_.load(std::memory_order_relaxed), world_->with([](sim::World& w) { return w.state_hash(); }));
    hash_.store(h, std::memory_order_relaxed);
    if (d / kCheckpointUs > before / kCheckpointUs) {
      std::lock_guard<std::mutex> lock(mu_);
      if (checkpoints_.size() < kMaxCheckpoints) checkpoints_.push_back(h);
    }
    clock_.advance_to_us(d);
  }
}

}  // namespace grasp::app
