#include "send_path.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <cerrno>

namespace grasp::link::detail {
namespace asio = boost::asio;

void SendPath::open(proto::Encoder encoder) {
  std::lock_guard<std::mutex> lock(mu_);
  encoder_ = std::move(encoder);
  phase_ = Phase::kHandshake;
}

void SendPath::go_up(proto::Encoder encoder) {
  std::lock_guard<std::mutex> lock(mu_);
  encoder_ = std::move(encoder);
  phase_ = Phase::kUp;
  sent_.fill(Sent{});
  // The count is read before the refresh, so a frame published in between stays counted as unsent.
  for (std::size_t i = 0; i < 2; ++i) {
    const std::uint64_t pub = frame_slots_[i].published();
    frame_slots_[i].refresh();
    last_published_[i] = pub;
  }
}

void SendPath::allow_direct_writes() {
  std::lock_guard<std::mutex> lock(mu_);
  direct_ok_ = true;
}

void SendPath::close() {
  std::lock_guard<std::mutex> lock(mu_);  // the producer never writes to a closed descriptor
  ++gen_;
  phase_ = Phase::kClosed;
  direct_ok_ = false;
  boost::system::error_code ignore;
  socket_.shutdown(Socket::shutdown_both, ignore);
  socket_.close(ignore);
  control_q_.clear();
  writing_ = false;
  tx_offset_ = 0;
}

void SendPath::pump() {
  std::lock_guard<std::mutex> lock(mu_);
  pump_locked();
}

std::int64_t SendPath::capture_of(std::uint32_t sequence) {
  std::lock_guard<std::mutex> lock(mu_);
  const Sent& s = sent_[sequence % kSentRing];
  return s.valid && s.sequence == sequence ? s.capture_us : -1;
}

std::vector<std::uint8_t>& SendPath::tx_buffer_locked() {
  // Reuse the buffer unless an aborted write of a closed connection still holds it.
  if (!tx_ || tx_.use_count() > 1) tx_ = std::make_shared<std::vector<std::uint8_t>>();
  return *tx_;
}

void SendPath::pump_locked() {
  if (writing_ || phase_ == Phase::kClosed) return;
  auto& buf = tx_buffer_locked();
  if (!control_q_.empty()) {
    buf.swap(control_q_.front());
    control_q_.pop_front();
  } else if (phase_ != Phase::kUp || !next_frame_into_locked(buf)) {
    return;
  }
  tx_offset_ = 0;
  start_write_locked();
}

// Link thread: writes *tx_ from tx_offset_ on.
void SendPath::start_write_locked() {
  writing_ = true;
  const std::uint64_t g = gen_;
  auto hold = tx_;
  asio::async_write(socket_, asio::buffer(*hold) + tx_offset_,
                    [this, g, hold](boost::system::error_code ec, std::size_t n) {
                      std::unique_lock<std::mutex> lock(mu_);
                      if (g != gen_) return;
                      writing_ = false;
                      tx_offset_ = 0;
                      if (ec) {
                        lock.unlock();
                        return on_write_error_("write: " + ec.message());
                      }
                      st_.add(&ClientStats::bytes_sent, n);
                      pump_locked();
                    });
}

bool SendPath::encode_frame_locked(CameraId cam, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                                   std::span<const std::uint8_t> jpeg, std::vector<std::uint8_t>& buf) {
  const std::uint32_t seq = encoder_.next_sequence();
  if (!proto::encode_frame_into(encoder_, cam, static_cast<std::uint64_t>(std::max<std::int64_t>(0, capture_us)), width,
                                height, jpeg, buf)) {
    return false;
  }
  sent_[seq % kSentRing] = Sent{seq, capture_us, true};
  st_.add(&ClientStats::frames_sent);
  return true;
}

bool SendPath::next_frame_into_locked(std::vector<std::uint8_t>& buf) {
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t i = (rr_ + k) % 2;
    // Read before the refresh: a frame published in between stays counted as unsent, so the
    // producer does not write a newer frame directly ahead of it (see submit_frame).
    const std::uint64_t pub = frame_slots_[i].published();
    if (!frame_slots_[i].refresh()) continue;
    if (pub > last_published_[i] + 1) st_.add(&ClientStats::frames_dropped, pub - last_published_[i] - 1);
    last_published_[i] = pub;
    const PendingFrame& f = frame_slots_[i].latest();
    const CameraId cam = i == 1 ? CameraId::kShelf : CameraId::kEffector;
    if (!encode_frame_locked(cam, f.capture_us, f.width, f.height, f.jpeg, buf)) continue;
    rr_ = i + 1;
    return true;
  }
  return false;
}

// Producer thread, direct_ok_ and nothing being written: the frame goes straight to the socket
// (non-blocking) instead of waking the link thread, one thread hand-off less per frame
// (docs/PERFORMANCE.md). What the kernel does not take at once, the link thread writes. A hard
// send error is left to the link thread, which sees the broken connection on its read.
bool SendPath::send_frame_now_locked(CameraId cam, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                                     std::span<const std::uint8_t> jpeg) {
  auto& buf = tx_buffer_locked();
  if (!encode_frame_locked(cam, capture_us, width, height, jpeg, buf)) return false;
  const ssize_t n = ::send(socket_.native_handle(), buf.data(), buf.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(buf.size())) {
    st_.add(&ClientStats::bytes_sent, buf.size());
    return true;
  }
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return true;
  finish_partial_send_locked(n);
  return true;
}

// Producer thread: the kernel took `sent_bytes` (maybe none) of *tx_; the link thread writes the rest.
void SendPath::finish_partial_send_locked(ssize_t sent_bytes) {
  tx_offset_ = sent_bytes > 0 ? static_cast<std::size_t>(sent_bytes) : 0;
  if (sent_bytes > 0) st_.add(&ClientStats::bytes_sent, static_cast<std::uint64_t>(sent_bytes));
  writing_ = true;  // reserved: nothing else may be written before the rest of this frame
  const std::uint64_t g = gen_;
  asio::post(io_, [this, g] {
    std::lock_guard<std::mutex> lock(mu_);
    if (g != gen_ || !writing_) return;
    start_write_locked();
  });
}

bool SendPath::no_frame_pending_locked() const noexcept {
  return frame_slots_[0].published() == last_published_[0] && frame_slots_[1].published() == last_published_[1];
}

bool SendPath::submit_frame(CameraId camera, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                            std::span<const std::uint8_t> jpeg) {
  {
    // Direct write when the link thread is idle and no earlier frame waits in a slot (it must not
    // be overtaken); otherwise the slot + wake-up below. try_lock: never wait for the link thread.
    std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
    if (lock.owns_lock() && direct_ok_ && !writing_ && control_q_.empty() && no_frame_pending_locked() &&
        send_frame_now_locked(camera, capture_us, width, height, jpeg)) {
      st_.add(&ClientStats::frames_submitted);
      return true;
    }
  }
  auto& slot = frame_slots_[cam_index(camera)];
  PendingFrame& f = slot.back();
  f.capture_us = capture_us;
  f.width = width;
  f.height = height;
  f.jpeg.assign(jpeg.begin(), jpeg.end());  // reuses capacity once frame sizes are stable
  slot.publish();
  st_.add(&ClientStats::frames_submitted);
  wake_link_thread();
  return true;
}

void SendPath::wake_link_thread() {
  if (wake_pending_.exchange(true, std::memory_order_acq_rel)) return;
  asio::post(io_, [this] {
    wake_pending_.store(false, std::memory_order_release);
    pump();
  });
}

}  // namespace grasp::link::detail
