#pragma once
// One connection of the server (private to grasp_host_link): a robot's or an operator's session.
//
// Network strand: everything but deliver_reply(), which the detector service's worker that
// answered a frame calls. tx_mu_ keeps that direct send and the strand's writes from
// interleaving, and guards the encoder (its sequence numbers).
//
// Lifecycle: start() -> the responder handshake (session::Responder: Hello, checked under the key
// its role and name hold -> the name and session-count rules -> HelloAck, then the peer's key
// confirmation) -> up: frames to the detector service, Telemetry to the observer, Tasks from an
// operator to its robot -> close() (any error, timeout, peer close or server stop).

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio.hpp>

#include "grasp/proto/frame.hpp"
#include "grasp/session/responder.hpp"
#include "grasp/session/watchdog.hpp"
#include "server_impl.hpp"

namespace grasp::host_link {

// The server side's link id in every frame it sends (session.cpp and session_handshake.cpp).
inline constexpr std::uint8_t kServerLinkId = 0;

class Session : public std::enable_shared_from_this<Session> {
 public:
  enum class State { kHandshake, kConfirming, kUp, kClosed };

  Session(Server::Impl& srv, boost::asio::ip::tcp::socket socket, std::uint64_t id);
  ~Session();

  void start();
  void close(const std::string& why);
  void send_task(const proto::TaskMsg& task);
  // A detector service worker: sends one reply (session_tx.cpp).
  void deliver_reply(detail::Reply reply, std::atomic<std::uint64_t>& last_send_us);

  [[nodiscard]] SessionInfo info() const;
  [[nodiscard]] State state() const noexcept;
  [[nodiscard]] bool is_operator() const { return operator_; }
  // Up, and its watchdog's limit has passed without a message: a namesake may take its name.
  [[nodiscard]] bool declared_dead(std::int64_t now_us) const noexcept {
    return responder_.up() && watchdog_.lost(now_us);
  }
  [[nodiscard]] const std::string& peer() const noexcept { return peer_; }

 private:
  // session_handshake.cpp
  void on_hello();
  bool keep_hello_bytes(std::size_t n);
  bool take_name(const session::Psk& key);
  bool name_free_on_up();
  void refuse_verified(const session::Psk& key, ErrorCode code, const std::string& why);
  void leave_pending();

  // session.cpp
  void schedule_tick();
  void on_tick();
  void read();
  void on_bytes(std::size_t n);
  void on_decode_error(const Error& e);
  void handle(proto::RawMessage raw, std::uint64_t receive_us);
  void refuse_handshake(ErrorCode code, const std::string& why);
  void on_confirmed(proto::RawMessage raw, std::uint64_t receive_us);
  bool start_robot();
  void on_message(proto::RawMessage raw, std::uint64_t receive_us);
  void on_frame(proto::RawMessage raw, std::uint64_t receive_us);
  void on_telemetry(const proto::TelemetryMsg& tm);
  void on_operator_task(const proto::TaskMsg& task);

  // session_tx.cpp
  template <typename M>
  void send_msg(const M& msg);
  bool enqueue_locked(std::vector<std::uint8_t> bytes, std::int64_t measure_from_us);
  void write_next_locked();
  void send_error_and_close(ErrorCode code, const std::string& message);
  void post_close(std::string why);

  struct Out {
    std::vector<std::uint8_t> bytes;
    std::int64_t measure_from_us;
  };

  Server::Impl& srv_;
  std::shared_ptr<detail::Counters> c_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::steady_timer timer_;
  std::uint64_t id_;
  std::string peer_;
  bool closed_state_ = false;  // close() ran (network strand)
  session::Responder responder_;
  bool operator_ = false;
  std::string robot_;
  proto::Encoder encoder_;
  proto::Decoder decoder_;
  session::Watchdog watchdog_;
  std::int64_t partial_since_us_ = -1;
  std::vector<std::uint8_t> rx_;
  std::vector<std::uint8_t> hello_bytes_;  // every byte received before the Hello was handled
  bool pending_ = true;                    // counted by the server's admission control
  bool authenticated_ = false;             // counted against max_sessions
  std::mutex tx_mu_;                       // guards encoder_, tx_, writing_, closed_ and writes to socket_
  std::deque<Out> tx_;
  bool writing_ = false;                       // an async_write (or a reserved rest of a worker's write) is in flight
  bool closed_ = false;                        // closed_state_, readable by the worker under tx_mu_
  std::shared_ptr<detail::RobotSlots> slots_;  // this robot's place in the detector service
  proto::TagAlgorithm tag_ = proto::TagAlgorithm::kHmacSha256;
  std::uint64_t frames_received_ = 0;
  std::atomic<std::uint64_t> detections_sent_{0};  // counted by the service's workers
  std::atomic<std::uint64_t> errors_{0};
  std::uint32_t task_id_ = 0;
  std::string fsm_state_;
};

// Network strand: encodes under the write lock (the encoder's sequence numbers and the socket are
// shared with the runner's deliver_reply) and queues.
template <typename M>
void Session::send_msg(const M& msg) {
  if (closed_state_) return;
  bool full = false;
  {
    std::lock_guard<std::mutex> lock(tx_mu_);
    if (closed_) return;
    full = !enqueue_locked(proto::encode_message(encoder_, msg), -1);
  }
  if (full) close("peer is not reading its replies (send queue full)");
}

}  // namespace grasp::host_link
