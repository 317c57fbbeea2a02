// Session: one connection's writes. The network strand queues and writes everything but the
// replies, which the detector service's worker sends itself when nothing else is in flight.
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "session.hpp"

namespace grasp::host_link {
namespace asio = boost::asio;

namespace {
constexpr std::size_t kMaxSendQueue = 64;  // replies a peer has not read yet; beyond: it is not reading
}  // namespace

// tx_mu_ held. False when the queue is full (the caller closes the session).
bool Session::enqueue_locked(std::vector<std::uint8_t> bytes, std::int64_t measure_from_us) {
  if (bytes.empty()) return true;
  if (tx_.size() >= kMaxSendQueue) {
    c_->error(ErrorCode::kTooLarge);
    return false;
  }
  tx_.push_back({std::move(bytes), measure_from_us});
  if (!writing_) write_next_locked();
  return true;
}

// tx_mu_ held, network strand (asio's socket operations belong to it). std::deque::push_back
// keeps references valid, so the runner may queue behind the element being written.
void Session::write_next_locked() {
  if (tx_.empty() || closed_) {
    writing_ = false;
    return;
  }
  writing_ = true;
  auto self = shared_from_this();
  asio::async_write(socket_, asio::buffer(tx_.front().bytes), [self](boost::system::error_code ec, std::size_t) {
    std::unique_lock<std::mutex> lock(self->tx_mu_);
    self->writing_ = false;
    if (self->closed_) return;
    if (ec) {
      lock.unlock();
      return self->close("write: " + ec.message());
    }
    if (self->tx_.front().measure_from_us >= 0 && self->slots_) {
      self->slots_->last_send_us.store(
          static_cast<std::uint64_t>(detail::now_us() - self->tx_.front().measure_from_us));
    }
    self->tx_.pop_front();
    self->write_next_locked();
  });
}

// A detector service worker: the reply goes straight to the socket (non-blocking) when nothing else is being
// written, instead of through the network strand: one thread wake-up less per frame
// (docs/PERFORMANCE.md). Anything the kernel does not take at once is queued for the strand,
// which also writes everything else; tx_mu_ keeps the two from interleaving. The runner holds
// tx_mu_ only to encode a small reply and make one send(), never during inference.
void Session::deliver_reply(detail::Reply reply, std::atomic<std::uint64_t>& last_send_us) {
  const std::int64_t t0 = detail::now_us();
  std::unique_lock<std::mutex> lock(tx_mu_);
  if (closed_) return;
  std::vector<std::uint8_t> bytes;
  std::int64_t measure_from_us = -1;
  if (auto* det = std::get_if<proto::DetectionsMsg>(&reply)) {
    // Counted before the write starts: whoever sees the reply sees the count.
    c_->add(&ServerStats::detections_sent);
    detections_sent_.fetch_add(1, std::memory_order_relaxed);
    bytes = proto::encode_message(encoder_, *det);
    measure_from_us = t0;
  } else {
    errors_.fetch_add(1, std::memory_order_relaxed);
    bytes = proto::encode_message(encoder_, std::get<proto::ErrorMsg>(reply));
  }
  // Invariant: !writing_ implies tx_ is empty, so behind a write in flight the reply just queues
  // (enqueue_locked starts no asio operation then: those belong to the network strand).
  if (writing_) {
    if (!enqueue_locked(std::move(bytes), measure_from_us))
      post_close("peer is not reading its replies (send queue full)");
    return;
  }
  const ssize_t n = ::send(socket_.native_handle(), bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(bytes.size())) {
    if (measure_from_us >= 0) last_send_us.store(static_cast<std::uint64_t>(detail::now_us() - measure_from_us));
    return;
  }
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
    post_close(std::string("write: ") + std::strerror(errno));
    return;
  }
  // The kernel took part of it (a full socket buffer): the network strand writes the rest.
  bytes.erase(bytes.begin(), bytes.begin() + std::max<ssize_t>(n, 0));
  tx_.push_back({std::move(bytes), measure_from_us});
  writing_ = true;  // reserved: nobody may write until the rest is out
  asio::post(srv_.net, [self = shared_from_this()] {
    std::lock_guard<std::mutex> relock(self->tx_mu_);
    self->write_next_locked();
  });
}

void Session::send_error_and_close(ErrorCode code, const std::string& message) {
  // Best effort: written synchronously with a tiny payload; the socket closes right after.
  {
    std::lock_guard<std::mutex> lock(tx_mu_);
    auto bytes = proto::encode_message(encoder_, proto::ErrorMsg{code, message.substr(0, proto::kMaxErrorMessage)});
    if (!writing_ && !closed_) {  // never interleave with a queued write
      boost::system::error_code ignore;
      socket_.non_blocking(true, ignore);
      asio::write(socket_, asio::buffer(bytes), ignore);
    }
  }
  close(message);
}

// Any thread: close on the network strand.
void Session::post_close(std::string why) {
  asio::post(srv_.net, [self = shared_from_this(), why = std::move(why)] { self->close(why); });
}

}  // namespace grasp::host_link
