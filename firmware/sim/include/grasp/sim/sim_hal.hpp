#pragma once
// hal/ backends over the simulated world: SimServoOutput (pulses -> servo dynamics) and
// SimCamera (renders the effector or shelf view). Nothing above hal/ can tell them from
// the real drivers: the servo backend takes the same pulse array, the camera delivers
// the same FrameView formats.
//
// Threading and time: SimWorld owns the World behind a mutex. The stepping thread (the
// lockstep driver) calls step_to(); the RT loop thread writes pulses; the capture thread
// renders. In lockstep the driver is
//   while ((d = clock.wait_for_sleeper()) >= 0) { sim.step_to(d); clock.advance_to_us(d); }
// Camera capture times are the world's time (start the clock at the world's time, 0).
// These backends take a mutex, so unlike the real ones they are not RT-safe; the sim
// never runs on an RT thread.

#include <array>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "grasp/hal/camera.hpp"
#include "grasp/hal/servo.hpp"
#include "grasp/sim/render.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {

class SimWorld {
 public:
  explicit SimWorld(World world) : world_(std::move(world)) {}

  // Exclusive access to the world for anything else (queries, teleports, tests).
  template <typename F>
  decltype(auto) with(F&& f) {
    std::lock_guard<std::mutex> lock(mu_);
    return f(world_);
  }
  // Advance the world to t_us (no-op when t_us <= now) and wake waiting cameras.
  void step_to(std::int64_t t_us);
  void step(std::int64_t dt_us);
  [[nodiscard]] std::int64_t now_us();
  // Block until the world's time reaches t_us or wall_timeout_us of real time passes (or
  // close() is called). True when the time was reached.
  bool wait_for_time(std::int64_t t_us, std::int64_t wall_timeout_us);
  void close();

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  World world_;
  bool closed_ = false;
};

class SimServoOutput final : public hal::ServoOutput {
 public:
  explicit SimServoOutput(std::shared_ptr<SimWorld> world);
  [[nodiscard]] std::size_t channel_count() const noexcept override { return channels_; }
  Status start() override;
  // Validated like the real backends (hal::pulses_valid); a 0 pulse leaves that servo holding.
  ErrorCode write_pulses_us(std::span<const std::uint16_t> pulses_us) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] std::uint64_t writes() const noexcept { return writes_; }

 private:
  std::shared_ptr<SimWorld> world_;
  std::size_t channels_ = 0;
  bool started_ = false;
  std::uint64_t writes_ = 0;
};

class SimCamera final : public hal::Camera {
 public:
  static constexpr std::uint32_t kSlots = 4;
  SimCamera(std::shared_ptr<SimWorld> world, CameraId id);

  // Any size in [16, 4096] x [16, 4096] (the field of view stays the camera's), RGB24,
  // BGR24 or YUV420 (even sizes), fps in (0, 1000].
  Result<hal::CameraConfig> configure(const hal::CameraConfig& requested) override;
  Status start() override;
  // The next frame at the configured rate in WORLD time: waits (up to timeout_us of real
  // time) until the world reaches the next capture time, then renders it.
  Result<hal::FrameView> next_frame(std::int64_t timeout_us) override;
  void release(const hal::FrameView& frame) noexcept override;
  void stop() noexcept override;

  // Render the current world state now, ignoring the frame rate (lockstep drivers that
  // want a frame at an exact tick). Same buffers and release() as next_frame.
  Result<hal::FrameView> capture_now();
  // Ground truth of a delivered, not yet released frame (per-object boxes).
  [[nodiscard]] std::span<const GroundTruthBox> ground_truth(const hal::FrameView& frame) const noexcept;
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  struct Slot {
    bool in_use = false;
    image::RgbImage rgb;
    std::vector<std::uint8_t> converted;
    std::vector<GroundTruthBox> gt;
  };
  Result<hal::FrameView> render_into_free_slot();

  std::shared_ptr<SimWorld> world_;
  CameraId id_;
  hal::CameraConfig cfg_;
  bool started_ = false;
  std::int64_t next_capture_us_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint64_t dropped_ = 0;
  std::array<Slot, kSlots> slots_;
  Renderer renderer_;
  std::vector<DrawItem> items_;
};

// RGB24 -> the requested packed or planar format (BT.601 full-range YUV for I420,
// as libjpeg-turbo's tjCompressFromYUV expects).
void convert_rgb(const image::RgbImage& rgb, hal::PixelFormat format, std::vector<std::uint8_t>& out);

}  // namespace grasp::sim
