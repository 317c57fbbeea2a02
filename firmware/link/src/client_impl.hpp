#pragma once
// Client::Impl (private to grasp_fw_link): the Boost.Asio adapter around the pure session core.
//
//   connection.cpp  connect, handshake driving (session::Initiator), heartbeats, loss, backoff,
//                   reconnects, stop
//   receive.cpp     the read loop and the dispatch of received messages into the RT loop's mailboxes
//   send_path.cpp   the write side and the producer's direct-write fast path (SendPath)
//   client.cpp      the public API
//
// Link-thread state is touched only by handlers on `io` (one thread). What other threads see is
// in atomics, the LatestBox mailboxes, telemetry_mu and SendPath's own lock.

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/asio.hpp>

#include "grasp/hal/latest_box.hpp"
#include "grasp/link/client.hpp"
#include "grasp/proto/frame.hpp"
#include "grasp/session/backoff.hpp"
#include "grasp/session/counters.hpp"
#include "grasp/session/initiator.hpp"
#include "grasp/session/watchdog.hpp"
#include "send_path.hpp"

namespace grasp::link {

struct Client::Impl {
  enum class State { kIdle, kConnecting, kHandshake, kUp, kWaiting, kStopped };

  Impl(ClientConfig c, ClientHooks h);

  // ---- connection.cpp (link thread) ----
  void connect();
  void fail_connect(const std::string& why);
  void schedule_retry();
  void close_socket();
  void drop(const std::string& why);
  void begin_handshake();
  void on_handshake_message(const proto::Message& m, proto::MessageType type);
  void session_up(const session::Established& est);
  void schedule_tick();
  void on_tick();
  void send_heartbeat();
  void stop_on_thread();
  // The link thread's body: runs `io`, and after an exception from a handler takes the link down
  // and runs it again (bounded, with backoff). Returns when stopped or given up.
  void run_thread();
  bool recover_thread(const std::string& what);  // false: give up

  // ---- receive.cpp (link thread) ----
  void read();
  bool drain(std::uint64_t g);  // false when the connection was dropped while handling
  void handle(const proto::RawMessage& raw);
  void dispatch(proto::Message& m, proto::MessageType type);
  void on_bad_input(const std::string& what);

  [[nodiscard]] std::int64_t now() const { return cfg.now_us(); }
  double uniform();

  ClientConfig cfg;
  ClientHooks hooks;
  boost::asio::io_context io{1};
  std::optional<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> guard;
  boost::asio::ip::tcp::socket socket{io};
  boost::asio::ip::tcp::resolver resolver{io};
  boost::asio::steady_timer deadline{io};  // connect / handshake timeout
  boost::asio::steady_timer tick{io};      // heartbeats + loss detection
  boost::asio::steady_timer retry{io};     // reconnect delay
  std::thread thread;
  std::atomic<bool> started{false};

  // Shared with other threads.
  std::atomic<bool> up{false};
  std::atomic<std::int64_t> last_rx_us{-1};
  std::atomic<proto::TagAlgorithm> tag{proto::TagAlgorithm::kHmacSha256};  // of the last session
  std::atomic<std::uint64_t> sessions{0};
  std::atomic<bool> failed{false};  // the link thread gave up
  std::array<hal::LatestBox<DetectionUpdate>, 2> det_boxes;
  hal::LatestBox<TaskUpdate> task_box;
  std::mutex telemetry_mu;
  std::optional<proto::TelemetryMsg> telemetry;
  session::CounterSet<ClientStats> st;
  // Bumped per connection (under SendPath's lock): handlers of a closed connection see a stale gen.
  std::atomic<std::uint64_t> gen{0};
  detail::SendPath tx;

  // Link-thread state.
  State state = State::kIdle;
  session::Initiator initiator;
  proto::Decoder decoder;
  session::Watchdog watchdog;
  session::Backoff backoff;
  std::mt19937_64 rng{std::random_device{}()};
  std::vector<std::uint8_t> rx_buf;
  int errors_this_connection = 0;
  std::uint64_t task_generation = 0;
  std::int64_t started_us = 0;
  int thread_restarts_in_row = 0;  // reset when a session comes up
  // The backoff restarts from initial_ms only once a session has stayed up for a whole watchdog
  // limit: a session the host closes at once (a namesake refused after coming up, a host that
  // keeps dropping us) then keeps the delay growing instead of reconnecting in a tight loop.
  std::int64_t backoff_reset_at_us = -1;  // -1: no reset pending
};

}  // namespace grasp::link
