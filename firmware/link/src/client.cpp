#include "grasp/link/client.hpp"

#include <sys/socket.h>
#include <time.h>

#include <cerrno>

#include <array>
#include <deque>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include <spdlog/spdlog.h>
#include <boost/asio.hpp>

#include "grasp/session/handshake.hpp"

namespace grasp::link {
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

std::int64_t monotonic_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

constexpr std::size_t kReadChunk = 64 * 1024;  // <= 64 KiB per feed never hits the Decoder's limit
constexpr std::size_t kMaxControlQueue = 16;
constexpr std::size_t kSentRing = 64;  // frame sequence -> capture time, for detection ages

struct PendingFrame {
  std::int64_t capture_us = -1;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  std::vector<std::uint8_t> jpeg;
};

struct AtomicStats {
  std::atomic<std::uint64_t> connect_attempts{0}, connect_failures{0}, handshake_failures{0}, sessions{0},
      disconnects{0}, heartbeat_timeouts{0}, frames_submitted{0}, frames_sent{0}, frames_dropped{0},
      detections_received{0}, tasks_received{0}, heartbeats_sent{0}, heartbeats_received{0}, errors_received{0},
      decode_errors{0}, bytes_sent{0}, bytes_received{0};
};

void bump(std::atomic<std::uint64_t>& c, std::uint64_t n = 1) { c.fetch_add(n, std::memory_order_relaxed); }

std::size_t cam_index(CameraId c) { return c == CameraId::kShelf ? 1 : 0; }

}  // namespace

Status validate(const ClientConfig& cfg) {
  if (cfg.host.empty()) return make_error(ErrorCode::kInvalidArgument, "link.host: must not be empty");
  if (cfg.port == 0) return make_error(ErrorCode::kInvalidArgument, "link.port: must be in [1, 65535], got 0");
  if (cfg.robot_name.empty() || cfg.robot_name.size() > proto::kMaxNameLength) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.robot_name: must be 1.." + std::to_string(proto::kMaxNameLength) + " characters");
  }
  if (cfg.psk.empty() && !cfg.allow_unsigned) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.psk_hex: a pre-shared key is required (or set link.allow_unsigned for development)");
  }
  if (!cfg.psk.empty() && cfg.psk.size() < proto::kMinPskSize) {
    return make_error(ErrorCode::kInvalidArgument, "link.psk_hex: must be >= " + std::to_string(proto::kMinPskSize) +
                                                       " bytes, got " + std::to_string(cfg.psk.size()));
  }
  if (cfg.heartbeat.period_ms < 10 || cfg.heartbeat.period_ms > 60'000) {
    return make_error(ErrorCode::kInvalidArgument, "link.heartbeat_period_ms: must be in [10, 60000], got " +
                                                       std::to_string(cfg.heartbeat.period_ms));
  }
  if (cfg.heartbeat.miss_limit < 1 || cfg.heartbeat.miss_limit > 100) {
    return make_error(ErrorCode::kInvalidArgument, "link.heartbeat_miss_limit: must be in [1, 100], got " +
                                                       std::to_string(cfg.heartbeat.miss_limit));
  }
  if (cfg.connect_timeout_ms < 1)
    return make_error(ErrorCode::kInvalidArgument, "link.connect_timeout_ms: must be >= 1");
  if (cfg.handshake_timeout_ms < 1)
    return make_error(ErrorCode::kInvalidArgument, "link.handshake_timeout_ms: must be >= 1");
  if (cfg.max_payload < 1024) return make_error(ErrorCode::kInvalidArgument, "link.max_payload: must be >= 1024");
  if (cfg.max_errors_per_connection < 1) {
    return make_error(ErrorCode::kInvalidArgument, "link.max_errors_per_connection: must be >= 1");
  }
  return session::validate(cfg.backoff);
}

struct Client::Impl {
  enum class State { kIdle, kConnecting, kHandshake, kUp, kWaiting, kStopped };

  Impl(ClientConfig c, ClientHooks h)
      : cfg(std::move(c)), hooks(std::move(h)), watchdog(cfg.heartbeat), backoff(cfg.backoff) {}

  ClientConfig cfg;
  ClientHooks hooks;
  asio::io_context io{1};
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> guard;
  tcp::socket socket{io};
  tcp::resolver resolver{io};
  asio::steady_timer deadline{io};  // connect / handshake timeout
  asio::steady_timer tick{io};      // heartbeats + loss detection
  asio::steady_timer retry{io};     // reconnect delay
  std::thread thread;
  std::atomic<bool> started{false};

  // Shared with other threads.
  std::atomic<bool> up{false};
  std::atomic<std::int64_t> last_rx_us{-1};
  std::atomic<proto::TagAlgorithm> tag{proto::TagAlgorithm::kHmacSha256};  // of the last session
  std::atomic<std::uint64_t> sessions{0};
  std::array<hal::LatestBox<PendingFrame>, 2> frame_slots;
  std::atomic<bool> wake_pending{false};
  std::array<hal::LatestBox<DetectionUpdate>, 2> det_boxes;
  hal::LatestBox<TaskUpdate> task_box;
  std::mutex telemetry_mu;
  std::optional<proto::TelemetryMsg> telemetry;
  AtomicStats st;

  // Link-thread state. The write side (encoder, sent, control_q, tx, tx_offset, writing, rr,
  // last_published, direct_ok and the socket's descriptor while it is open) is also used by the
  // producer's direct write in submit_frame, so it is guarded by tx_mu; the producer only ever
  // try_locks it, so it never waits for the link thread.
  std::mutex tx_mu;
  bool direct_ok = false;  // up, socket open: the producer may write a frame itself
  State state = State::kIdle;
  std::atomic<std::uint64_t> gen{0};  // bumped per connection: handlers of a closed connection see a stale gen
  proto::Encoder encoder;
  proto::Decoder decoder;
  std::string nonce;
  session::Watchdog watchdog;
  session::Backoff backoff;
  std::mt19937_64 rng{std::random_device{}()};
  std::vector<std::uint8_t> rx_buf = std::vector<std::uint8_t>(kReadChunk);
  std::deque<std::vector<std::uint8_t>> control_q;
  std::shared_ptr<std::vector<std::uint8_t>> tx;
  std::size_t tx_offset = 0;  // bytes of *tx already written (the producer's partial direct write)
  bool writing = false;
  struct Sent {
    std::uint32_t sequence = 0;
    std::int64_t capture_us = -1;
    bool valid = false;
  };
  std::array<Sent, kSentRing> sent{};
  std::array<std::uint64_t, 2> last_published{0, 0};
  std::size_t rr = 0;
  int errors_this_connection = 0;
  std::uint64_t task_generation = 0;
  std::int64_t started_us = 0;

  std::int64_t now() const { return cfg.now_us(); }
  double uniform() {
    if (cfg.uniform01) return cfg.uniform01();
    return std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  }

  // ---- connection lifecycle (link thread) ----
  void connect() {
    if (state == State::kStopped) return;
    state = State::kConnecting;
    const std::uint64_t g = ++gen;
    bump(st.connect_attempts);
    deadline.expires_after(std::chrono::milliseconds(cfg.connect_timeout_ms));
    deadline.async_wait([this, g](boost::system::error_code ec) {
      if (ec || g != gen || state != State::kConnecting) return;
      boost::system::error_code ignore;
      resolver.cancel();
      socket.close(ignore);  // the pending connect completes with operation_aborted
    });
    resolver.async_resolve(cfg.host, std::to_string(cfg.port),
                           [this, g](boost::system::error_code ec, tcp::resolver::results_type results) {
                             if (g != gen) return;
                             if (ec) return fail_connect("resolve " + cfg.host + ": " + ec.message());
                             asio::async_connect(socket, results,
                                                 [this, g](boost::system::error_code ec2, const tcp::endpoint&) {
                                                   if (g != gen) return;
                                                   if (ec2) return fail_connect("connect: " + ec2.message());
                                                   begin_handshake();
                                                 });
                           });
  }

  void fail_connect(const std::string& why) {
    bump(st.connect_failures);
    spdlog::debug("link: {}:{} {}", cfg.host, cfg.port, why);
    schedule_retry();
  }

  void schedule_retry() {
    if (state == State::kStopped) return;
    close_socket();
    state = State::kWaiting;
    const std::int64_t delay_ms = backoff.next_delay_ms(uniform());
    const std::uint64_t g = gen;
    retry.expires_after(std::chrono::milliseconds(delay_ms));
    retry.async_wait([this, g](boost::system::error_code ec) {
      if (ec || g != gen || state != State::kWaiting) return;
      connect();
    });
  }

  void close_socket() {
    {
      std::lock_guard<std::mutex> lock(tx_mu);  // the producer never writes to a closed descriptor
      ++gen;
      direct_ok = false;
      boost::system::error_code ignore;
      socket.shutdown(tcp::socket::shutdown_both, ignore);
      socket.close(ignore);
      control_q.clear();
      writing = false;
      tx_offset = 0;
    }
    deadline.cancel();
    tick.cancel();
    errors_this_connection = 0;
    if (up.exchange(false)) {
      bump(st.disconnects);
      if (hooks.on_link_change) hooks.on_link_change(false);
    }
  }

  void drop(const std::string& why) {
    if (state == State::kStopped) return;
    if (state == State::kHandshake) bump(st.handshake_failures);
    spdlog::warn("link: connection to {}:{} lost: {}", cfg.host, cfg.port, why);
    schedule_retry();
  }

  void begin_handshake() {
    deadline.cancel();
    boost::system::error_code ignore;
    socket.set_option(tcp::no_delay(true), ignore);
    state = State::kHandshake;
    auto enc = proto::Encoder::create({cfg.link_id, cfg.psk, 0, {}});
    auto dec = proto::Decoder::create({cfg.max_payload, cfg.psk, nullptr});
    if (!enc || !dec) return drop("codec setup failed");
    {
      std::lock_guard<std::mutex> lock(tx_mu);
      encoder = std::move(*enc);
    }
    decoder = std::move(*dec);
    nonce = proto::make_nonce();
    proto::Hello hello;
    hello.role = proto::Role::kFirmware;
    hello.robot_name = cfg.robot_name;
    hello.capabilities = cfg.capabilities;
    hello.nonce = nonce;
    enqueue_msg(hello);
    const std::uint64_t g = gen;
    deadline.expires_after(std::chrono::milliseconds(cfg.handshake_timeout_ms));
    deadline.async_wait([this, g](boost::system::error_code ec) {
      if (ec || g != gen || state != State::kHandshake) return;
      drop("handshake timed out after " + std::to_string(cfg.handshake_timeout_ms) + " ms");
    });
    read();
  }

  void on_hello_ack(const proto::HelloAck& ack) {
    if (auto s = session::check_hello_ack(ack, nonce); !s) return drop("handshake: " + s.error().describe());
    // Our Hello listed cfg.capabilities: only a tag offered there may be taken.
    const bool poly = session::session_uses_poly1305(cfg.capabilities, ack.capabilities);
    auto keys = session::session_codec_keys(cfg.psk, nonce, ack.nonce, poly, session::HandshakeRole::kInitiator);
    if (!keys) return drop("handshake: " + keys.error().describe());
    auto enc = proto::Encoder::create({cfg.link_id, keys->send, 0, {}, keys->tag});
    auto dec = proto::Decoder::create({cfg.max_payload, keys->receive, nullptr, keys->tag});
    if (!enc || !dec) return drop("session codec setup failed");
    if (decoder.buffered() != 0) return drop("handshake: peer sent data before the session key was confirmed");
    {
      std::lock_guard<std::mutex> lock(tx_mu);
      encoder = std::move(*enc);
    }
    decoder = std::move(*dec);
    deadline.cancel();
    state = State::kUp;
    backoff.reset();
    const std::int64_t t = now();
    watchdog.start(t);
    last_rx_us.store(t, std::memory_order_relaxed);
    {
      std::lock_guard<std::mutex> lock(tx_mu);
      sent.fill(Sent{});
      // Frames captured while the link was down are stale: never send them. The count is read
      // before the refresh, so a frame published in between stays counted as unsent.
      for (std::size_t i = 0; i < 2; ++i) {
        const std::uint64_t pub = frame_slots[i].published();
        frame_slots[i].refresh();
        last_published[i] = pub;
      }
    }
    send_heartbeat();  // key confirmation: the host's session goes up on this
    {
      std::lock_guard<std::mutex> lock(tx_mu);
      direct_ok = true;
    }
    up.store(true, std::memory_order_release);
    if (hooks.on_link_change) hooks.on_link_change(true);
    sessions.fetch_add(1, std::memory_order_relaxed);
    bump(st.sessions);
    tag.store(keys->tag, std::memory_order_relaxed);
    spdlog::info("link: connected to {}:{} as '{}' (host '{}', {} tags)", cfg.host, cfg.port, cfg.robot_name,
                 ack.robot_name, cfg.psk.empty() ? std::string_view("no") : proto::to_string(keys->tag));
    schedule_tick();
  }

  // ---- timers ----
  void schedule_tick() {
    const std::uint64_t g = gen;
    // A quarter period: loss is noticed at most period/4 late.
    tick.expires_after(std::chrono::microseconds(std::max<std::int64_t>(1000, watchdog.period_us() / 4)));
    tick.async_wait([this, g](boost::system::error_code ec) {
      if (ec || g != gen || state != State::kUp) return;
      on_tick();
    });
  }

  void on_tick() {
    const std::int64_t t = now();
    if (watchdog.lost(t)) {
      bump(st.heartbeat_timeouts);
      return drop("no message from the host for " + std::to_string((t - watchdog.last_rx_us()) / 1000) + " ms");
    }
    if (watchdog.heartbeat_due(t)) {
      send_heartbeat();
      std::optional<proto::TelemetryMsg> tm;
      {
        std::lock_guard<std::mutex> lock(telemetry_mu);
        tm.swap(telemetry);
      }
      if (tm) enqueue_msg(*tm);
    }
    schedule_tick();
  }

  void send_heartbeat() {
    proto::HeartbeatMsg hb;
    hb.uptime_us = static_cast<std::uint64_t>(std::max<std::int64_t>(0, now() - started_us));
    enqueue_msg(hb);
    bump(st.heartbeats_sent);
  }

  // ---- writing ----
  // Link thread: encodes under tx_mu (the encoder is shared with the producer's direct write).
  template <typename M>
  void enqueue_msg(const M& msg) {
    std::lock_guard<std::mutex> lock(tx_mu);
    if (control_q.size() >= kMaxControlQueue) control_q.pop_front();  // bounded; heartbeats are periodic anyway
    control_q.push_back(proto::encode_message(encoder, msg));
    pump_locked();
  }

  // tx_mu held.
  std::vector<std::uint8_t>& tx_buffer() {
    // Reuse the buffer unless an aborted write of a closed connection still holds it.
    if (!tx || tx.use_count() > 1) tx = std::make_shared<std::vector<std::uint8_t>>();
    return *tx;
  }

  // tx_mu held, link thread.
  void pump_locked() {
    if (writing || (state != State::kUp && state != State::kHandshake)) return;
    auto& buf = tx_buffer();
    if (!control_q.empty()) {
      buf.swap(control_q.front());
      control_q.pop_front();
    } else if (state != State::kUp || !next_frame_into(buf)) {
      return;
    }
    tx_offset = 0;
    start_write_locked();
  }

  // tx_mu held, link thread: writes *tx from tx_offset on.
  void start_write_locked() {
    writing = true;
    const std::uint64_t g = gen;
    auto hold = tx;
    asio::async_write(socket, asio::buffer(*hold) + tx_offset,
                      [this, g, hold](boost::system::error_code ec, std::size_t n) {
                        std::unique_lock<std::mutex> lock(tx_mu);
                        if (g != gen) return;
                        writing = false;
                        tx_offset = 0;
                        if (ec) {
                          lock.unlock();
                          return drop("write: " + ec.message());
                        }
                        bump(st.bytes_sent, n);
                        pump_locked();
                      });
  }

  // Producer thread, tx_mu held, direct_ok and nothing being written: the frame goes straight to
  // the socket (non-blocking) instead of waking the link thread, one thread hand-off less per
  // frame (docs/PERFORMANCE.md). What the kernel does not take at once, the link thread writes.
  // A hard send error is left to the link thread, which sees the broken connection on its read.
  bool send_frame_now_locked(CameraId cam, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                             std::span<const std::uint8_t> jpeg) {
    auto& buf = tx_buffer();
    const std::uint32_t seq = encoder.next_sequence();
    if (!proto::encode_frame_into(encoder, cam, static_cast<std::uint64_t>(std::max<std::int64_t>(0, capture_us)),
                                  width, height, jpeg, buf)) {
      return false;
    }
    sent[seq % kSentRing] = Sent{seq, capture_us, true};
    bump(st.frames_sent);
    const ssize_t n = ::send(socket.native_handle(), buf.data(), buf.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(buf.size())) {
      bump(st.bytes_sent, buf.size());
      return true;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return true;
    tx_offset = n > 0 ? static_cast<std::size_t>(n) : 0;
    if (n > 0) bump(st.bytes_sent, static_cast<std::uint64_t>(n));
    writing = true;  // reserved: nothing else may be written before the rest of this frame
    const std::uint64_t g = gen;
    asio::post(io, [this, g] {
      std::lock_guard<std::mutex> lock(tx_mu);
      if (g != gen || !writing) return;
      start_write_locked();
    });
    return true;
  }

  bool next_frame_into(std::vector<std::uint8_t>& buf) {
    for (std::size_t k = 0; k < 2; ++k) {
      const std::size_t i = (rr + k) % 2;
      // Read before the refresh: a frame published in between stays counted as unsent, so the
      // producer does not write a newer frame directly ahead of it (see submit_frame).
      const std::uint64_t pub = frame_slots[i].published();
      if (!frame_slots[i].refresh()) continue;
      if (pub > last_published[i] + 1) bump(st.frames_dropped, pub - last_published[i] - 1);
      last_published[i] = pub;
      const PendingFrame& f = frame_slots[i].latest();
      const std::uint32_t seq = encoder.next_sequence();
      const CameraId cam = i == 1 ? CameraId::kShelf : CameraId::kEffector;
      if (!proto::encode_frame_into(encoder, cam, static_cast<std::uint64_t>(std::max<std::int64_t>(0, f.capture_us)),
                                    f.width, f.height, f.jpeg, buf)) {
        continue;
      }
      sent[seq % kSentRing] = Sent{seq, f.capture_us, true};
      bump(st.frames_sent);
      rr = i + 1;
      return true;
    }
    return false;
  }

  // ---- reading ----
  void read() {
    const std::uint64_t g = gen;
    socket.async_read_some(asio::buffer(rx_buf), [this, g](boost::system::error_code ec, std::size_t n) {
      if (g != gen) return;
      if (ec) return drop(ec == asio::error::eof ? std::string("host closed the connection") : "read: " + ec.message());
      bump(st.bytes_received, n);
      std::size_t off = 0;
      while (off < n) {
        off += decoder.feed(rx_buf.data() + off, n - off);
        if (!drain(g)) return;
      }
      read();
    });
  }

  // False when the connection was dropped while handling.
  bool drain(std::uint64_t g) {
    while (auto r = decoder.next()) {
      if (!r->ok()) {
        bump(st.decode_errors);
        spdlog::warn("link: bad data from host: {}", r->error().describe());
        if (state == State::kHandshake || ++errors_this_connection >= cfg.max_errors_per_connection) {
          drop("too many bad frames from the host");
          return false;
        }
        continue;
      }
      handle(r->value());
      if (g != gen) return false;
    }
    return true;
  }

  void handle(const proto::RawMessage& raw) {
    auto parsed = proto::parse_message(raw);
    if (!parsed) {
      bump(st.decode_errors);
      spdlog::warn("link: bad {} from host: {}", proto::to_string(raw.header.type), parsed.error().describe());
      if (state == State::kHandshake || ++errors_this_connection >= cfg.max_errors_per_connection) {
        drop("too many bad messages from the host");
      }
      return;
    }
    proto::Message& m = *parsed;
    if (state == State::kHandshake) {
      if (auto* ack = std::get_if<proto::HelloAck>(&m)) return on_hello_ack(*ack);
      if (auto* err = std::get_if<proto::ErrorMsg>(&m)) {
        bump(st.errors_received);
        return drop("host refused the session: " + std::string(to_string(err->code)) + ": " + err->message);
      }
      return drop(std::string("handshake: unexpected ") + std::string(proto::to_string(raw.header.type)));
    }
    const std::int64_t t = now();
    watchdog.on_receive(t);
    last_rx_us.store(t, std::memory_order_relaxed);
    if (auto* det = std::get_if<proto::DetectionsMsg>(&m)) {
      bump(st.detections_received);
      Sent s;
      {
        std::lock_guard<std::mutex> lock(tx_mu);
        s = sent[det->frame_sequence % kSentRing];
      }
      auto& box = det_boxes[cam_index(det->camera)];
      DetectionUpdate& u = box.back();
      u.capture_us = (s.valid && s.sequence == det->frame_sequence) ? s.capture_us : -1;
      u.received_us = t;
      u.msg = std::move(*det);
      if (hooks.on_detections) hooks.on_detections(u);
      box.publish();
    } else if (auto* task = std::get_if<proto::TaskMsg>(&m)) {
      bump(st.tasks_received);
      spdlog::info("link: task {} received ({} groups): \"{}\"", task->task_id, task->goal.groups.size(),
                   task->goal.instruction);
      TaskUpdate& u = task_box.back();
      u.generation = ++task_generation;
      u.task = std::move(*task);
      if (hooks.on_task) hooks.on_task(u);
      task_box.publish();
    } else if (std::holds_alternative<proto::HeartbeatMsg>(m)) {
      bump(st.heartbeats_received);
    } else if (auto* err = std::get_if<proto::ErrorMsg>(&m)) {
      bump(st.errors_received);
      spdlog::warn("link: host reported {}: {}", to_string(err->code), err->message);
    } else {
      bump(st.decode_errors);
      spdlog::warn("link: unexpected {} from host", proto::to_string(raw.header.type));
    }
  }

  void stop_on_thread() {
    state = State::kStopped;
    boost::system::error_code ignore;
    resolver.cancel();
    {
      std::lock_guard<std::mutex> lock(tx_mu);
      ++gen;
      direct_ok = false;
      socket.shutdown(tcp::socket::shutdown_both, ignore);
      socket.close(ignore);
    }
    deadline.cancel();
    tick.cancel();
    retry.cancel();
    if (up.exchange(false)) {
      bump(st.disconnects);
      if (hooks.on_link_change) hooks.on_link_change(false);
    }
    guard.reset();
  }
};

Result<std::unique_ptr<Client>> Client::create(ClientConfig config, ClientHooks hooks) {
  if (auto s = validate(config); !s) return s.error();
  if (!config.now_us) config.now_us = monotonic_now_us;
  return std::unique_ptr<Client>(new Client(std::make_unique<Impl>(std::move(config), std::move(hooks))));
}

Client::Client(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Client::~Client() { stop(); }

void Client::start() {
  Impl& d = *impl_;
  if (d.started.exchange(true)) return;
  d.started_us = d.now();
  d.guard.emplace(d.io.get_executor());
  asio::post(d.io, [&d] { d.connect(); });
  d.thread = std::thread([&d] {
    try {
      d.io.run();
    } catch (const std::exception& e) {
      // Nothing in the handlers throws by design; if something does, the link goes down
      // (the loop sees it as a lost link and holds) rather than the process dying.
      spdlog::error("link: thread stopped: {}", e.what());
      d.up.store(false);
    }
  });
}

void Client::stop() noexcept {
  Impl& d = *impl_;
  if (!d.thread.joinable()) return;
  asio::post(d.io, [&d] { d.stop_on_thread(); });
  d.thread.join();
}

bool Client::submit_frame(CameraId camera, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                          std::span<const std::uint8_t> jpeg) {
  Impl& d = *impl_;
  if (!d.up.load(std::memory_order_acquire) || width == 0 || height == 0 || jpeg.size() < 2) return false;
  {
    // Direct write when the link thread is idle and no earlier frame waits in a slot (it must not
    // be overtaken); otherwise the slot + wake-up below. try_lock: never wait for the link thread.
    std::unique_lock<std::mutex> lock(d.tx_mu, std::try_to_lock);
    if (lock.owns_lock() && d.direct_ok && !d.writing && d.control_q.empty() &&
        d.frame_slots[0].published() == d.last_published[0] && d.frame_slots[1].published() == d.last_published[1] &&
        d.send_frame_now_locked(camera, capture_us, width, height, jpeg)) {
      bump(d.st.frames_submitted);
      return true;
    }
  }
  auto& slot = d.frame_slots[cam_index(camera)];
  PendingFrame& f = slot.back();
  f.capture_us = capture_us;
  f.width = width;
  f.height = height;
  f.jpeg.assign(jpeg.begin(), jpeg.end());  // reuses capacity once frame sizes are stable
  slot.publish();
  bump(d.st.frames_submitted);
  if (!d.wake_pending.exchange(true, std::memory_order_acq_rel)) {
    asio::post(d.io, [&d] {
      d.wake_pending.store(false, std::memory_order_release);
      std::lock_guard<std::mutex> lock(d.tx_mu);
      d.pump_locked();
    });
  }
  return true;
}

void Client::submit_telemetry(const proto::TelemetryMsg& telemetry) {
  std::lock_guard<std::mutex> lock(impl_->telemetry_mu);
  impl_->telemetry = telemetry;
}

bool Client::telemetry_pending() const {
  std::lock_guard<std::mutex> lock(impl_->telemetry_mu);
  return impl_->telemetry.has_value();
}

hal::LatestBox<DetectionUpdate>& Client::detections(CameraId camera) noexcept {
  return impl_->det_boxes[cam_index(camera)];
}

hal::LatestBox<TaskUpdate>& Client::tasks() noexcept { return impl_->task_box; }

LinkStatus Client::status() const noexcept {
  return LinkStatus{impl_->up.load(std::memory_order_acquire), impl_->last_rx_us.load(std::memory_order_relaxed),
                    impl_->sessions.load(std::memory_order_relaxed), impl_->tag.load(std::memory_order_relaxed)};
}

ClientStats Client::stats() const {
  const AtomicStats& a = impl_->st;
  auto g = [](const std::atomic<std::uint64_t>& c) { return c.load(std::memory_order_relaxed); };
  ClientStats s;
  s.connect_attempts = g(a.connect_attempts);
  s.connect_failures = g(a.connect_failures);
  s.handshake_failures = g(a.handshake_failures);
  s.sessions = g(a.sessions);
  s.disconnects = g(a.disconnects);
  s.heartbeat_timeouts = g(a.heartbeat_timeouts);
  s.frames_submitted = g(a.frames_submitted);
  s.frames_sent = g(a.frames_sent);
  s.frames_dropped = g(a.frames_dropped);
  s.detections_received = g(a.detections_received);
  s.tasks_received = g(a.tasks_received);
  s.heartbeats_sent = g(a.heartbeats_sent);
  s.heartbeats_received = g(a.heartbeats_received);
  s.errors_received = g(a.errors_received);
  s.decode_errors = g(a.decode_errors);
  s.bytes_sent = g(a.bytes_sent);
  s.bytes_received = g(a.bytes_received);
  return s;
}

const ClientConfig& Client::config() const noexcept { return impl_->cfg; }

}  // namespace grasp::link
