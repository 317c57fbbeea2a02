#include "grasp/sim/sim_hal.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace grasp::sim {

void SimWorld::step_to(std::int64_t t_us) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    const std::int64_t dt = t_us - world_.now_us();
    if (dt > 0) world_.step(dt);
  }
  cv_.notify_all();
}

void SimWorld::step(std::int64_t dt_us) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    world_.step(dt_us);
  }
  cv_.notify_all();
}

std::int64_t SimWorld::now_us() {
  std::lock_guard<std::mutex> lock(mu_);
  return world_.now_us();
}

bool SimWorld::wait_for_time(std::int64_t t_us, std::int64_t wall_timeout_us) {
  std::unique_lock<std::mutex> lock(mu_);
  return cv_.wait_for(lock, std::chrono::microseconds(std::max<std::int64_t>(0, wall_timeout_us)), [&] {
    return closed_ || world_.now_us() >= t_us;
  }) && !closed_;
}

void SimWorld::close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

SimServoOutput::SimServoOutput(std::shared_ptr<SimWorld> world) : world_(std::move(world)) {
  channels_ = world_->with([](World& w) { return w.arm().channel_count(); });
}

Status SimServoOutput::start() {
  started_ = true;
  return {};
}

ErrorCode SimServoOutput::write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept {
  if (!hal::pulses_valid(pulses_us, channels_)) return ErrorCode::kInvalidArgument;
  if (!started_) return ErrorCode::kIo;
  world_->with([&](World& w) { w.arm().command_pulses_us(pulses_us); });
  ++writes_;
  return ErrorCode::kOk;
}

void SimServoOutput::stop() noexcept { started_ = false; }

SimCamera::SimCamera(std::shared_ptr<SimWorld> world, CameraId id) : world_(std::move(world)), id_(id) {
  const CameraSpec spec = world_->with(
      [&](World& w) { return id_ == CameraId::kEffector ? w.config().effector : w.config().shelf_camera; });
  cfg_.width = spec.width;
  cfg_.height = spec.height;
  cfg_.format = hal::PixelFormat::kRgb24;
  cfg_.fps = 30.0;
}

Result<hal::CameraConfig> SimCamera::configure(const hal::CameraConfig& requested) {
  if (started_) return make_error(ErrorCode::kInvalidArgument, "sim camera: configure() while started; stop() first");
  if (requested.width < 16 || requested.height < 16 || requested.width > 4096 || requested.height > 4096)
    return make_error(ErrorCode::kInvalidArgument, "sim camera: width/height must be in [16, 4096], got " +
                                                       std::to_string(requested.width) + "x" +
                                                       std::to_string(requested.height));
  if (!(requested.fps > 0.0 && requested.fps <= 1000.0))
    return make_error(ErrorCode::kInvalidArgument, "sim camera: fps must be in (0, 1000]");
  hal::CameraConfig applied = requested;
  if (applied.format == hal::PixelFormat::kYuv420) {  // I420 needs even sizes
    applied.width &= ~1u;
    applied.height &= ~1u;
  }
  cfg_ = applied;
  return applied;
}

Status SimCamera::start() {
  started_ = true;
  next_capture_us_ = world_->now_us();
  return {};
}

void SimCamera::stop() noexcept {
  started_ = false;
  for (Slot& s : slots_) s.in_use = false;
}

Result<hal::FrameView> SimCamera::next_frame(std::int64_t timeout_us) {
  if (!started_) return make_error(ErrorCode::kInvalidArgument, "sim camera: next_frame() before start()");
  if (!world_->wait_for_time(next_capture_us_, timeout_us))
    return make_error(ErrorCode::kTimeout, "sim camera: the world did not reach the next capture time");
  const auto period_us = static_cast<std::int64_t>(std::llround(1e6 / cfg_.fps));
  const std::int64_t now = world_->now_us();
  // Schedule on the rate grid; if the world jumped ahead, skip the missed frames.
  next_capture_us_ += period_us;
  if (next_capture_us_ <= now) next_capture_us_ = now + period_us - (now - next_capture_us_) % period_us;
  return render_into_free_slot();
}

Result<hal::FrameView> SimCamera::capture_now() {
  if (!started_) return make_error(ErrorCode::kInvalidArgument, "sim camera: capture_now() before start()");
  return render_into_free_slot();
}

Result<hal::FrameView> SimCamera::render_into_free_slot() {
  std::uint32_t slot = kSlots;
  for (std::uint32_t i = 0; i < kSlots; ++i)
    if (!slots_[i].in_use) {
      slot = i;
      break;
    }
  if (slot == kSlots) {
    ++dropped_;
    return make_error(ErrorCode::kTimeout, "sim camera: no free buffer (all " + std::to_string(kSlots) +
                                               " frames are held; release() them)");
  }
  // Snapshot under the lock, render outside it so the loop thread is not held up.
  CameraModel cam;
  Lighting light;
  std::uint64_t seed = 0;
  std::int64_t t_us = 0;
  world_->with([&](World& w) {
    w.draw_list(id_, items_);
    cam = w.camera(id_);
    light = w.lighting();
    seed = w.frame_seed(id_);
    t_us = w.now_us();
  });
  // Same field of view at the configured size.
  const double sx = static_cast<double>(cfg_.width) / cam.width, sy = static_cast<double>(cfg_.height) / cam.height;
  cam.fx *= sx;
  cam.cx *= sx;
  cam.fy *= sy;
  cam.cy *= sy;
  cam.width = cfg_.width;
  cam.height = cfg_.height;
  Slot& s = slots_[slot];
  renderer_.render(items_, cam, light, seed, s.rgb, &s.gt);
  s.in_use = true;

  hal::FrameView f;
  f.format = cfg_.format;
  f.width = cfg_.width;
  f.height = cfg_.height;
  f.capture_time_us = t_us;
  f.sequence = sequence_++;
  f.slot = slot;
  if (cfg_.format == hal::PixelFormat::kRgb24) {
    f.planes[0] = s.rgb.pixels.data();
    f.strides_bytes[0] = 3 * f.width;
  } else {
    convert_rgb(s.rgb, cfg_.format, s.converted);
    f.planes[0] = s.converted.data();
    if (cfg_.format == hal::PixelFormat::kBgr24) {
      f.strides_bytes[0] = 3 * f.width;
    } else {
      const std::size_t ysz = static_cast<std::size_t>(f.width) * f.height;
      f.planes[1] = s.converted.data() + ysz;
      f.planes[2] = s.converted.data() + ysz + ysz / 4;
      f.strides_bytes = {f.width, f.width / 2, f.width / 2};
    }
  }
  return f;
}

void SimCamera::release(const hal::FrameView& frame) noexcept {
  if (frame.slot < kSlots) slots_[frame.slot].in_use = false;
}

std::span<const GroundTruthBox> SimCamera::ground_truth(const hal::FrameView& frame) const noexcept {
  if (frame.slot >= kSlots || !slots_[frame.slot].in_use) return {};
  return slots_[frame.slot].gt;
}

void convert_rgb(const image::RgbImage& rgb, hal::PixelFormat format, std::vector<std::uint8_t>& out) {
  const std::uint32_t W = rgb.width, H = rgb.height;
  const std::uint8_t* in = rgb.pixels.data();
  if (format == hal::PixelFormat::kRgb24) {
    out.assign(rgb.pixels.begin(), rgb.pixels.end());
    return;
  }
  if (format == hal::PixelFormat::kBgr24) {
    out.resize(rgb.pixels.size());
    for (std::size_t i = 0; i < rgb.pixels.size(); i += 3) {
      out[i] = in[i + 2];
      out[i + 1] = in[i + 1];
      out[i + 2] = in[i];
    }
    return;
  }
  // I420, BT.601 full range (JFIF): Y = 0.299 R + 0.587 G + 0.114 B; chroma averaged over 2x2.
  const std::size_t ysz = static_cast<std::size_t>(W) * H;
  out.resize(ysz + 2 * (ysz / 4));
  std::uint8_t* Y = out.data();
  std::uint8_t* U = Y + ysz;
  std::uint8_t* V = U + ysz / 4;
  for (std::size_t i = 0; i < ysz; ++i) {
    const int r = in[3 * i], g = in[3 * i + 1], b = in[3 * i + 2];
    Y[i] = static_cast<std::uint8_t>((77 * r + 150 * g + 29 * b + 128) >> 8);
  }
  for (std::uint32_t v = 0; v + 1 < H; v += 2) {
    for (std::uint32_t u = 0; u + 1 < W; u += 2) {
      int r = 0, g = 0, b = 0;
      for (std::uint32_t dv = 0; dv < 2; ++dv)
        for (std::uint32_t du = 0; du < 2; ++du) {
          const std::uint8_t* p = in + 3 * ((static_cast<std::size_t>(v + dv)) * W + u + du);
          r += p[0];
          g += p[1];
          b += p[2];
        }
      r = (r + 2) / 4;
      g = (g + 2) / 4;
      b = (b + 2) / 4;
      const int cb = 128 + ((-43 * r - 85 * g + 128 * b + 128) >> 8);
      const int cr = 128 + ((128 * r - 107 * g - 21 * b + 128) >> 8);
      const std::size_t ci = static_cast<std::size_t>(v / 2) * (W / 2) + u / 2;
      U[ci] = static_cast<std::uint8_t>(std::clamp(cb, 0, 255));
      V[ci] = static_cast<std::uint8_t>(std::clamp(cr, 0, 255));
    }
  }
}

}  // namespace grasp::sim
