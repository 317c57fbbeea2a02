#pragma once
// Lockstep simulation over a real link: when may the control loop see a host reply, and when
// must simulated time wait for one?
//
// The simulated world runs faster than real time, so a reply that took 3 ms of wall time over
// TCP would otherwise land at an arbitrary simulated instant (and a slow host would look
// instant). The gate fixes that, as Gazebo's lockstep does for PX4 SITL:
//   - a captured frame is in flight until its reply arrives; at most one per camera, so the
//     host never drops one (newest-wins only matters when frames queue up);
//   - its reply is delivered to the loop at capture + latency (simulated), never earlier;
//   - simulated time may not pass that instant while the reply is missing: the world waits for
//     the host. If the reply never comes (host gone), the driver abandons the frame after a
//     wall-clock timeout and time goes on, so the FSM sees stale data and holds.
// With the host deterministic for a given JPEG, a run is then deterministic from the sim seed.
//
// Pure logic, one thread (the driver serializes access).

#include <array>
#include <cstdint>
#include <optional>

#include "grasp/proto/scene.hpp"

namespace grasp::app {

template <typename Reply>
class ReplyGate {
 public:
  explicit ReplyGate(std::int64_t latency_us) noexcept : latency_us_(latency_us < 0 ? 0 : latency_us) {}

  [[nodiscard]] bool in_flight(CameraId cam) const noexcept { return slot(cam).capture_us >= 0; }

  // A frame of `cam` captured at capture_us is about to be sent (mark it before sending: the reply
  // may arrive before the send call returns). Ignored (false) while one is in flight.
  bool on_capture(CameraId cam, std::int64_t capture_us) noexcept {
    Slot& s = slot(cam);
    if (s.capture_us >= 0 || capture_us < 0) return false;
    s.capture_us = capture_us;
    s.reply.reset();
    return true;
  }

  // The frame of `cam` in flight was never sent after all (the link refused it).
  void cancel(CameraId cam) noexcept {
    Slot& s = slot(cam);
    s.capture_us = -1;
    s.reply.reset();
  }

  // The host answered the frame of `cam` captured at capture_us. False (ignored) when that frame
  // is not the one in flight (a late reply to an abandoned frame, or a peer's confusion).
  bool on_reply(CameraId cam, std::int64_t capture_us, Reply reply) noexcept {
    Slot& s = slot(cam);
    if (s.capture_us < 0 || s.capture_us != capture_us || s.reply) return false;
    s.reply = std::move(reply);
    return true;
  }

  // True when advancing simulated time to t_us would pass the delivery time of a frame whose
  // reply has not arrived yet.
  [[nodiscard]] bool must_wait(std::int64_t t_us) const noexcept {
    for (const Slot& s : slots_) {
      if (s.capture_us >= 0 && !s.reply && s.capture_us + latency_us_ <= t_us) return true;
    }
    return false;
  }

  // Hands every reply due at or before t_us to f(camera, capture_us, reply) and frees its slot.
  template <typename F>
  void deliver_due(std::int64_t t_us, F&& f) {
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      Slot& s = slots_[i];
      if (s.capture_us >= 0 && s.reply && s.capture_us + latency_us_ <= t_us) {
        const std::int64_t c = s.capture_us;
        Reply r = std::move(*s.reply);
        s.capture_us = -1;
        s.reply.reset();
        f(static_cast<CameraId>(i), c, r);
      }
    }
  }

  // Gives up on every frame that must_wait(t_us) would wait for. Returns how many.
  int abandon_overdue(std::int64_t t_us) noexcept {
    int n = 0;
    for (Slot& s : slots_) {
      if (s.capture_us >= 0 && !s.reply && s.capture_us + latency_us_ <= t_us) {
        s.capture_us = -1;
        ++n;
      }
    }
    abandoned_ += static_cast<std::uint64_t>(n);
    return n;
  }

  [[nodiscard]] std::uint64_t abandoned() const noexcept { return abandoned_; }
  [[nodiscard]] std::int64_t latency_us() const noexcept { return latency_us_; }

 private:
  struct Slot {
    std::int64_t capture_us = -1;  // -1: nothing in flight
    std::optional<Reply> reply;
  };
  Slot& slot(CameraId c) noexcept { return slots_[static_cast<std::size_t>(c) & 1u]; }
  [[nodiscard]] const Slot& slot(CameraId c) const noexcept { return slots_[static_cast<std::size_t>(c) & 1u]; }

  std::int64_t latency_us_;
  std::array<Slot, 2> slots_{};
  std::uint64_t abandoned_ = 0;
};

}  // namespace grasp::app
