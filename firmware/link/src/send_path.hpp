#pragma once
// The client's write side (private to grasp_fw_link): the encoder, the control queue, the
// per-camera latest-wins frame slots, the sent-frame ring for detection ages, and the producer's
// direct-write fast path.
//
// Threads. Everything here is guarded by mu_, also the socket's descriptor while the producer
// writes to it. The link thread locks it (pump, enqueue, open/close); the capture thread (ONE
// producer) only ever try_locks it in submit_frame(), so it never waits for the link thread.

#include <sys/types.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio.hpp>

#include "grasp/hal/latest_box.hpp"
#include "grasp/link/client.hpp"
#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/session/counters.hpp"

namespace grasp::link::detail {

inline std::size_t cam_index(CameraId c) { return c == CameraId::kShelf ? 1 : 0; }

class SendPath {
 public:
  enum class Phase : std::uint8_t { kClosed, kHandshake, kUp };
  using Socket = boost::asio::ip::tcp::socket;

  // `gen` is the connection generation (bumped under mu_ by close()); `on_write_error` runs on the
  // link thread when an asynchronous write fails.
  SendPath(boost::asio::io_context& io, Socket& socket, std::atomic<std::uint64_t>& gen,
           session::CounterSet<ClientStats>& stats, std::function<void(const std::string&)> on_write_error)
      : io_(io), socket_(socket), gen_(gen), st_(stats), on_write_error_(std::move(on_write_error)) {}

  // ---- link thread ----
  // A connection starts its handshake with `encoder` (the PSK one).
  void open(proto::Encoder encoder);
  // The handshake is done: frames may flow under `encoder` (the session one). Frames captured
  // while the link was down are stale and discarded. The key confirmation goes first: enqueue it
  // before allow_direct_writes().
  void go_up(proto::Encoder encoder);
  void allow_direct_writes();
  // Shuts the socket down and closes it, drops everything queued; bumps the generation so
  // handlers of the closed connection see it is stale.
  void close();
  // Encodes and queues a control message (bounded; the oldest goes first) and starts writing.
  template <typename M>
  void enqueue(const M& msg) {
    std::lock_guard<std::mutex> lock(mu_);
    if (control_q_.size() >= kMaxControlQueue) control_q_.pop_front();  // heartbeats are periodic anyway
    control_q_.push_back(proto::encode_message(encoder_, msg));
    pump_locked();
  }
  // The producer's wake-up: write pending frames.
  void pump();
  // The capture time of the frame `sequence` answers; -1 when it is no longer remembered.
  [[nodiscard]] std::int64_t capture_of(std::uint32_t sequence);

  // ---- capture thread (ONE producer) ----
  bool submit_frame(CameraId camera, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                    std::span<const std::uint8_t> jpeg);

 private:
  static constexpr std::size_t kMaxControlQueue = 16;
  static constexpr std::size_t kSentRing = 64;  // frame sequence -> capture time, for detection ages

  struct PendingFrame {
    std::int64_t capture_us = -1;
    std::uint16_t width = 0;
    std::uint16_t height = 0;
    std::vector<std::uint8_t> jpeg;
  };
  struct Sent {
    std::uint32_t sequence = 0;
    std::int64_t capture_us = -1;
    bool valid = false;
  };

  std::vector<std::uint8_t>& tx_buffer_locked();
  void pump_locked();
  void start_write_locked();
  bool next_frame_into_locked(std::vector<std::uint8_t>& buf);
  bool encode_frame_locked(CameraId cam, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                           std::span<const std::uint8_t> jpeg, std::vector<std::uint8_t>& buf);
  bool send_frame_now_locked(CameraId cam, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                             std::span<const std::uint8_t> jpeg);
  void finish_partial_send_locked(ssize_t sent_bytes);
  [[nodiscard]] bool no_frame_pending_locked() const noexcept;
  void wake_link_thread();

  boost::asio::io_context& io_;
  Socket& socket_;
  std::atomic<std::uint64_t>& gen_;
  session::CounterSet<ClientStats>& st_;
  std::function<void(const std::string&)> on_write_error_;

  std::array<hal::LatestBox<PendingFrame>, 2> frame_slots_;  // producer writes, link thread reads
  std::atomic<bool> wake_pending_{false};

  std::mutex mu_;
  Phase phase_ = Phase::kClosed;
  bool direct_ok_ = false;  // up, socket open: the producer may write a frame itself
  proto::Encoder encoder_;
  std::deque<std::vector<std::uint8_t>> control_q_;
  std::shared_ptr<std::vector<std::uint8_t>> tx_;
  std::size_t tx_offset_ = 0;  // bytes of *tx_ already written (the producer's partial direct write)
  bool writing_ = false;
  std::array<Sent, kSentRing> sent_{};
  std::array<std::uint64_t, 2> last_published_{0, 0};
  std::size_t rr_ = 0;
};

}  // namespace grasp::link::detail
