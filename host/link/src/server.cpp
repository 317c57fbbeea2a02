#include "grasp/host_link/server.hpp"

#include <time.h>

#include <sys/socket.h>

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <unordered_set>
#include <variant>

#include <spdlog/spdlog.h>
#include <boost/asio.hpp>

#include "grasp/link/handshake.hpp"

namespace grasp::host_link {
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

std::int64_t now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

constexpr std::size_t kReadChunk = 64 * 1024;
constexpr std::size_t kMaxSendQueue = 64;  // replies a peer has not read yet; beyond: it is not reading

using Counter = std::atomic<std::uint64_t>;
void bump(Counter& c, std::uint64_t n = 1) { c.fetch_add(n, std::memory_order_relaxed); }

struct Counters {
  Counter connections_accepted{0}, connections_refused{0}, sessions_up{0}, sessions_closed{0}, active_connections{0},
      live_session_objects{0}, handshake_failures{0}, handshake_timeouts{0}, slow_peer_timeouts{0},
      heartbeat_timeouts{0}, protocol_errors{0}, frames_received{0}, frames_processed{0}, frames_inline{0},
      frames_handed_off{0}, frames_dropped{0}, jpeg_errors{0}, detector_errors{0}, detections_sent{0}, tasks_sent{0},
      operator_tasks{0}, telemetry_received{0};
  std::array<Counter, 32> by_code{};
  void error(ErrorCode code) {
    bump(protocol_errors);
    const auto i = static_cast<std::size_t>(code);
    if (i < by_code.size()) bump(by_code[i]);
  }
};

// Detached worker threads are counted so stop() can wait for every one of them.
struct WorkerRegistry {
  std::mutex mu;
  std::condition_variable cv;
  int live = 0;
};

struct FrameJob {
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> payload;
  std::uint64_t receive_us = 0;
};

using Reply = std::variant<proto::DetectionsMsg, proto::ErrorMsg>;

// How many I/O pool threads may run inference inline at once: io_threads - 1, so at least one
// pool thread is always free for socket I/O, heartbeats and timeouts of every session.
struct InlineBudget {
  std::atomic<int> busy{0};
  int limit = 0;
  bool try_claim() noexcept {
    int b = busy.load(std::memory_order_relaxed);
    while (b < limit) {
      if (busy.compare_exchange_weak(b, b + 1, std::memory_order_acq_rel)) return true;
    }
    return false;
  }
  void release() noexcept { busy.fetch_sub(1, std::memory_order_acq_rel); }
};

// The inference side of one robot session. Shared by the session (network strand), its worker
// thread and, when inference runs inline, the I/O pool thread that read the frame; it outlives a
// closed session until its current frame is done. Exactly one runner at a time (`busy`): the
// detector and decoder are not thread-safe, and replies of one session leave in frame order.
struct Worker {
  std::mutex mu;
  std::condition_variable cv;
  // Latest wins per camera: a shelf frame must not drop the effector frame the control loop
  // waits for (or the reverse). Served alternately when both are waiting.
  std::array<std::optional<FrameJob>, 2> slots;
  std::size_t last_served = 1;
  std::vector<std::uint8_t> spare;  // recycled payload buffer
  bool stop = false;
  bool busy = false;  // a runner (the worker thread or an inline pool thread) owns the slots' next frame
  std::shared_ptr<const GoalState> goal;
  std::uint32_t task_id = 0;
  std::vector<std::string> queries;
  std::vector<perception::LabeledBox> goal_boxes;

  std::unique_ptr<perception::Detector> detector;
  std::optional<image::JpegDecoder> jpeg;
  image::RgbImage image;  // decode target, owned by the current runner
  perception::SimilarityConfig similarity;
  std::atomic<std::uint64_t> last_send_us{0};
  std::function<void(Reply)> deliver;  // writes the reply (Session::deliver_reply), on the runner's thread
  std::shared_ptr<Counters> counters;
  std::shared_ptr<ServerObserver> observer;
  std::string robot;
  std::atomic<std::uint64_t> processed{0}, dropped{0}, inlined{0};

  void set_goal(const GoalState& g, std::uint32_t id) {
    auto shared = std::make_shared<const GoalState>(g);
    std::vector<std::string> q;
    std::unordered_set<std::string> seen;
    for (const auto& grp : g.groups) {
      if (!grp.query.empty() && seen.insert(grp.query).second) q.push_back(grp.query);
    }
    auto boxes = perception::goal_boxes(g);
    std::lock_guard<std::mutex> lock(mu);
    goal = std::move(shared);
    task_id = id;
    queries = std::move(q);
    goal_boxes = std::move(boxes);
  }

  enum class Route {
    kQueued,   // a runner is busy with this session: it takes the frame when done
    kInline,   // the caller claimed an inline slot of `budget` and must call run_inline()
    kHandOff,  // the worker thread was woken
  };

  // Network strand. `dropped_one`: an unprocessed frame of the same camera was overwritten.
  Route push(FrameJob job, InlineBudget* budget, bool& dropped_one) {
    // The camera is the payload's first byte; anything else is the runner's parse error to report.
    const std::size_t cam = !job.payload.empty() && job.payload[0] == 1 ? 1 : 0;
    dropped_one = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      auto& slot = slots[cam];
      if (slot) {
        dropped_one = true;
        spare.swap(slot->payload);
      }
      slot = std::move(job);
      if (busy) return Route::kQueued;
      if (budget != nullptr && budget->try_claim()) {
        busy = true;
        return Route::kInline;
      }
    }
    cv.notify_one();
    return Route::kHandOff;
  }

  void shutdown() {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
    }
    cv.notify_one();
  }

  // Dedicated worker thread: the fallback when no inline slot is free (and the only runner with
  // io_threads = 1).
  void run() {
    for (;;) {
      Taken t;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return stop || (!busy && (slots[0].has_value() || slots[1].has_value())); });
        if (stop) return;
        busy = true;
        take_locked(t);
      }
      if (!serve_until_empty(t)) return;
    }
  }

  // An I/O pool thread that claimed an inline slot in push(): serve this session's frames until
  // its slots are empty, then give the slot back. Frames arriving meanwhile are read by the other
  // pool threads and only replace the latest-frame slots (counted as dropped when overwritten).
  void run_inline(InlineBudget& budget) {
    Taken t;
    bool have = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      if (!stop && (slots[0] || slots[1])) {
        take_locked(t);
        have = true;
      } else {
        busy = false;
      }
    }
    if (have) serve_until_empty(t, /*inline_runner=*/true);
    budget.release();
  }

 private:
  struct Taken {
    FrameJob job;
    std::shared_ptr<const GoalState> goal;
    std::uint32_t id = 0;
    std::vector<std::string> queries;
    std::vector<perception::LabeledBox> boxes;
  };

  // mu held, a slot is full.
  void take_locked(Taken& t) {
    const std::size_t other = 1 - last_served;
    const std::size_t pick = slots[other].has_value() ? other : last_served;
    last_served = pick;
    t.job = std::move(*slots[pick]);
    slots[pick].reset();
    t.goal = goal;
    t.id = task_id;
    t.queries = queries;
    t.boxes = goal_boxes;
  }

  // busy held by the caller. Processes `t`, then every frame that arrived meanwhile; clears busy
  // when the slots are empty. False when stopped.
  bool serve_until_empty(Taken& t, bool inline_runner = false) {
    for (;;) {
      Reply reply = process(t.job, image, t.goal, t.id, t.queries, t.boxes);
      // Counted before the reply leaves: whoever sees the reply sees the count.
      processed.fetch_add(1, std::memory_order_relaxed);
      bump(counters->frames_processed);
      if (inline_runner) {
        inlined.fetch_add(1, std::memory_order_relaxed);
        bump(counters->frames_inline);
      }
      deliver(std::move(reply));
      std::lock_guard<std::mutex> lock(mu);
      if (spare.capacity() < t.job.payload.capacity()) spare.swap(t.job.payload);
      if (stop) {
        busy = false;
        return false;
      }
      if (!slots[0] && !slots[1]) {
        busy = false;
        return true;
      }
      take_locked(t);
    }
  }

 public:
  Reply process(const FrameJob& job, image::RgbImage& image, const std::shared_ptr<const GoalState>& g,
                std::uint32_t id, const std::vector<std::string>& q, const std::vector<perception::LabeledBox>& boxes) {
    const std::int64_t t0 = now_us();
    auto frame = proto::parse_frame_view(job.payload);
    if (!frame)
      return proto::ErrorMsg{frame.error().code,
                             "frame " + std::to_string(job.sequence) + ": " + frame.error().message};
    if (auto s = jpeg->decode(frame->jpeg, image); !s) {
      bump(counters->jpeg_errors);
      return proto::ErrorMsg{s.error().code, "frame " + std::to_string(job.sequence) +
                                                 ": corrupt JPEG: " + s.error().message.substr(0, 512)};
    }
    const std::int64_t t1 = now_us();
    proto::DetectionsMsg msg;
    msg.frame_sequence = job.sequence;
    msg.camera = frame->camera;
    if (!q.empty()) {
      auto dets = detector->detect(image, q);
      if (!dets) {
        bump(counters->detector_errors);
        return proto::ErrorMsg{dets.error().code, "frame " + std::to_string(job.sequence) + ": detector " +
                                                      std::string(detector->name()) + ": " + dets.error().message};
      }
      msg.detections = std::move(*dets);
      if (msg.detections.size() > proto::kMaxDetections) msg.detections.resize(proto::kMaxDetections);
    }
    if (frame->camera == CameraId::kShelf && g && !boxes.empty()) {
      msg.goal_similarity =
          perception::goal_similarity(boxes, std::span<const Detection>(msg.detections), similarity).score;
    }
    const std::int64_t t2 = now_us();
    msg.timings.receive_us = job.receive_us;
    msg.timings.decode_us = static_cast<std::uint64_t>(t1 - t0);
    msg.timings.inference_us = static_cast<std::uint64_t>(t2 - t1);
    // A reply cannot carry its own send time: this is the previous reply's (encode + write).
    msg.timings.send_us = last_send_us.load(std::memory_order_relaxed);
    if (observer) observer->on_frame(FrameRecord{robot, id, *frame, msg});
    return msg;
  }
};

}  // namespace

Status validate(const ServerConfig& cfg) {
  auto bad = [](std::string m) { return Status(make_error(ErrorCode::kInvalidArgument, std::move(m))); };
  boost::system::error_code ec;
  asio::ip::make_address(cfg.bind_address, ec);
  if (ec) return bad("link.bind: not an IP address: \"" + cfg.bind_address + "\"");
  if (cfg.name.empty() || cfg.name.size() > proto::kMaxNameLength) return bad("link.name: must be 1..64 characters");
  if (cfg.psk.empty() && !cfg.allow_unsigned) {
    return bad("link.psk_hex: a pre-shared key is required (or set link.allow_unsigned for development)");
  }
  if (!cfg.psk.empty() && cfg.psk.size() < proto::kMinPskSize) {
    return bad("link.psk_hex: must be >= " + std::to_string(proto::kMinPskSize) + " bytes, got " +
               std::to_string(cfg.psk.size()));
  }
  if (cfg.max_sessions < 1 || cfg.max_sessions > 1024) {
    return bad("link.max_sessions: must be in [1, 1024], got " + std::to_string(cfg.max_sessions));
  }
  if (cfg.heartbeat.period_ms < 10 || cfg.heartbeat.period_ms > 60'000) {
    return bad("link.heartbeat_period_ms: must be in [10, 60000], got " + std::to_string(cfg.heartbeat.period_ms));
  }
  if (cfg.heartbeat.miss_limit < 1 || cfg.heartbeat.miss_limit > 100) {
    return bad("link.heartbeat_miss_limit: must be in [1, 100], got " + std::to_string(cfg.heartbeat.miss_limit));
  }
  if (cfg.handshake_timeout_ms < 1) return bad("link.handshake_timeout_ms: must be >= 1");
  if (cfg.frame_timeout_ms < 1) return bad("link.frame_timeout_ms: must be >= 1");
  if (cfg.max_payload < 1024) return bad("link.max_payload: must be >= 1024");
  if (cfg.max_errors_per_session < 1) return bad("link.max_errors_per_session: must be >= 1");
  if (cfg.io_threads < 1 || cfg.io_threads > 64) {
    return bad("link.io_threads: must be in [1, 64], got " + std::to_string(cfg.io_threads));
  }
  return {};
}

class Session;

struct Server::Impl {
  explicit Impl(ServerConfig c) : cfg(std::move(c)), io(static_cast<int>(cfg.io_threads)) {
    budget->limit = static_cast<int>(cfg.io_threads) - 1;
  }
  ServerConfig cfg;
  DetectorFactory factory;
  // io_threads threads run `io`. All network state (sessions, sockets, timers, the maps below)
  // lives on one strand, `net`, so it is touched by one thread at a time exactly as with a single
  // network thread; only inference (run_inline) runs off the strand.
  asio::io_context io;
  asio::strand<asio::io_context::executor_type> net{asio::make_strand(io)};
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> guard;
  tcp::acceptor acceptor{net};  // accepted sockets (and so all their handlers) use the strand
  std::vector<std::thread> threads;
  std::shared_ptr<InlineBudget> budget = std::make_shared<InlineBudget>();
  std::shared_ptr<Counters> counters = std::make_shared<Counters>();
  std::shared_ptr<WorkerRegistry> workers = std::make_shared<WorkerRegistry>();
  std::shared_ptr<ServerObserver> observer;  // set before start(), read-only afterwards
  std::atomic<std::uint16_t> bound_port{0};
  std::atomic<bool> running{false};

  // Network-thread state.
  std::uint64_t next_id = 1;
  std::map<std::uint64_t, std::weak_ptr<Session>> connections;
  std::map<std::string, std::weak_ptr<Session>> robots;
  std::optional<proto::TaskMsg> default_task;
  std::map<std::string, proto::TaskMsg> robot_tasks;

  void accept();
  Status deliver_task(const std::string& robot, const proto::TaskMsg& task);
  void close_all();
};

namespace {
std::string describe(const tcp::socket& s) {
  boost::system::error_code ec;
  auto ep = s.remote_endpoint(ec);
  return ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
}
}  // namespace

class Session : public std::enable_shared_from_this<Session> {
 public:
  enum class State { kHandshake, kConfirming, kUp, kClosed };

  Session(Server::Impl& srv, tcp::socket socket, std::uint64_t id)
      : srv_(srv),
        c_(srv.counters),
        socket_(std::move(socket)),
        timer_(srv.net),
        id_(id),
        peer_(describe(socket_)),
        watchdog_(srv.cfg.heartbeat) {
    bump(c_->live_session_objects);
  }
  ~Session() { c_->live_session_objects.fetch_sub(1, std::memory_order_relaxed); }

  void start() {
    boost::system::error_code ignore;
    socket_.set_option(tcp::no_delay(true), ignore);
    accepted_us_ = now_us();
    auto enc = proto::Encoder::create({0, srv_.cfg.psk, 0, {}});
    auto dec = proto::Decoder::create({srv_.cfg.max_payload, srv_.cfg.psk, nullptr});
    if (!enc || !dec) return close("codec setup failed");
    encoder_ = std::move(*enc);
    decoder_ = std::move(*dec);
    schedule_tick();
    read();
  }

  void close(const std::string& why) {
    if (state_ == State::kClosed) return;
    const bool was_up = state_ == State::kUp;
    state_ = State::kClosed;
    {
      // Under the write lock: the worker never writes to a closed (and maybe reused) descriptor.
      std::lock_guard<std::mutex> lock(tx_mu_);
      closed_ = true;
      boost::system::error_code ignore;
      socket_.shutdown(tcp::socket::shutdown_both, ignore);
      socket_.close(ignore);
      tx_.clear();
    }
    timer_.cancel();
    if (worker_) worker_->shutdown();
    worker_.reset();
    auto it = srv_.robots.find(robot_);
    if (it != srv_.robots.end() && it->second.lock().get() == this) srv_.robots.erase(it);
    srv_.connections.erase(id_);
    c_->active_connections.fetch_sub(1, std::memory_order_relaxed);
    bump(c_->sessions_closed);
    if (was_up) {
      spdlog::info("{} '{}' ({}) disconnected: {}", operator_ ? "operator" : "robot", robot_, peer_, why);
    } else {
      spdlog::debug("connection {} closed: {}", peer_, why);
    }
  }

  void send_task(const proto::TaskMsg& task) {
    if (state_ != State::kUp || operator_) return;
    task_id_ = task.task_id;
    if (worker_) worker_->set_goal(task.goal, task.task_id);
    bump(c_->tasks_sent);
    send_msg(task);
    spdlog::info("robot '{}': task {} sent: \"{}\" ({} groups)", robot_, task.task_id, task.goal.instruction,
                 task.goal.groups.size());
  }

  // Worker thread: the reply goes straight to the socket (non-blocking) when nothing else is
  // being written, instead of through the network thread: one thread wake-up less per frame
  // (docs/PERFORMANCE.md). Anything the kernel does not take at once is queued for the network
  // thread, which also writes everything else; tx_mu_ keeps the two from interleaving. The
  // worker holds tx_mu_ only to encode a small reply and make one send(), never during inference.
  void deliver_reply(Reply reply, std::atomic<std::uint64_t>& last_send_us) {
    const std::int64_t t0 = now_us();
    std::unique_lock<std::mutex> lock(tx_mu_);
    if (closed_) return;
    std::vector<std::uint8_t> bytes;
    std::int64_t measure_from_us = -1;
    if (auto* det = std::get_if<proto::DetectionsMsg>(&reply)) {
      // Counted before the write starts: whoever sees the reply sees the count.
      bump(c_->detections_sent);
      detections_sent_.fetch_add(1, std::memory_order_relaxed);
      bytes = proto::encode_message(encoder_, *det);
      measure_from_us = t0;
    } else {
      errors_.fetch_add(1, std::memory_order_relaxed);
      bytes = proto::encode_message(encoder_, std::get<proto::ErrorMsg>(reply));
    }
    // Invariant: !writing_ implies tx_ is empty, so behind a write in flight the reply just queues
    // (enqueue_locked starts no asio operation then: those belong to the network thread).
    if (writing_) {
      if (!enqueue_locked(std::move(bytes), measure_from_us))
        post_close("peer is not reading its replies (send queue full)");
      return;
    }
    const ssize_t n = ::send(socket_.native_handle(), bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(bytes.size())) {
      if (measure_from_us >= 0) last_send_us.store(static_cast<std::uint64_t>(now_us() - measure_from_us));
      return;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      post_close(std::string("write: ") + std::strerror(errno));
      return;
    }
    // The kernel took part of it (a full socket buffer): the network thread writes the rest.
    bytes.erase(bytes.begin(), bytes.begin() + std::max<ssize_t>(n, 0));
    tx_.push_back({std::move(bytes), measure_from_us});
    writing_ = true;  // reserved: nobody may write until the rest is out
    asio::post(srv_.net, [self = shared_from_this()] {
      std::lock_guard<std::mutex> relock(self->tx_mu_);
      self->write_next_locked();
    });
  }

  [[nodiscard]] SessionInfo info() const {
    SessionInfo i;
    i.robot = robot_;
    i.operator_connection = operator_;
    i.up = state_ == State::kUp;
    i.frames_received = frames_received_;
    if (worker_) {
      i.frames_processed = worker_->processed.load();
      i.frames_dropped = worker_->dropped.load();
      i.frames_inline = worker_->inlined.load();
    }
    i.detections_sent = detections_sent_.load(std::memory_order_relaxed);
    i.errors = errors_.load(std::memory_order_relaxed);
    i.task_id = task_id_;
    i.fsm_state = fsm_state_;
    i.tag = tag_;
    return i;
  }

  [[nodiscard]] State state() const { return state_; }
  [[nodiscard]] bool is_operator() const { return operator_; }

 private:
  void schedule_tick() {
    const std::int64_t tick_us = std::clamp<std::int64_t>(srv_.cfg.heartbeat.period_ms * 250, 2'000, 50'000);
    timer_.expires_after(std::chrono::microseconds(tick_us));
    timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
      if (ec || self->state_ == State::kClosed) return;
      self->on_tick();
    });
  }

  void on_tick() {
    const std::int64_t t = now_us();
    if (state_ != State::kUp && t - accepted_us_ > srv_.cfg.handshake_timeout_ms * 1000) {
      bump(c_->handshake_timeouts);
      return close("handshake not completed within " + std::to_string(srv_.cfg.handshake_timeout_ms) + " ms");
    }
    if (partial_since_us_ >= 0 && t - partial_since_us_ > srv_.cfg.frame_timeout_ms * 1000) {
      bump(c_->slow_peer_timeouts);
      spdlog::warn("{}: frame incomplete after {} ms (slow peer), closing", peer_, srv_.cfg.frame_timeout_ms);
      return close("slow peer: frame incomplete after " + std::to_string(srv_.cfg.frame_timeout_ms) + " ms");
    }
    if (state_ == State::kUp) {
      if (watchdog_.lost(t)) {
        bump(c_->heartbeat_timeouts);
        return close("no message for " + std::to_string((t - watchdog_.last_rx_us()) / 1000) + " ms");
      }
      if (watchdog_.heartbeat_due(t)) {
        send_msg(proto::HeartbeatMsg{static_cast<std::uint64_t>(t - accepted_us_)});
      }
    }
    schedule_tick();
  }

  void read() {
    socket_.async_read_some(
        asio::buffer(rx_), [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
          if (self->state_ == State::kClosed) return;
          if (ec) return self->close(ec == asio::error::eof ? std::string("peer closed") : "read: " + ec.message());
          self->on_bytes(n);
        });
  }

  void on_bytes(std::size_t n) {
    const std::int64_t t = now_us();
    // Receive time of a frame: from the read that brought its first byte to the one that completed it.
    const std::int64_t frame_start = partial_since_us_ >= 0 ? partial_since_us_ : t;
    bool completed = false;
    std::size_t off = 0;
    while (off < n) {
      off += decoder_.feed(rx_.data() + off, n - off);
      while (auto r = decoder_.next()) {
        completed = true;
        if (!r->ok()) {
          on_decode_error(r->error());
        } else {
          handle(std::move(r->value()), static_cast<std::uint64_t>(t - frame_start));
        }
        if (state_ == State::kClosed) return;
      }
    }
    if (decoder_.buffered() == 0) {
      partial_since_us_ = -1;
    } else if (completed || partial_since_us_ < 0) {
      partial_since_us_ = t;
    }
    read();
  }

  void on_decode_error(const Error& e) {
    c_->error(e.code);
    const std::uint64_t errors = errors_.fetch_add(1, std::memory_order_relaxed) + 1;
    if (state_ != State::kUp) {
      bump(c_->handshake_failures);
      spdlog::warn("{}: handshake refused: {}", peer_, e.describe());
      send_error_and_close(e.code, "handshake: " + e.message);
      return;
    }
    spdlog::warn("robot '{}': bad data: {}", robot_, e.describe());
    if (errors >= static_cast<std::uint64_t>(srv_.cfg.max_errors_per_session)) {
      send_error_and_close(e.code, "too many errors (" + std::to_string(errors) + "), last: " + e.message);
      return;
    }
    send_msg(proto::ErrorMsg{e.code, e.message.substr(0, proto::kMaxErrorMessage)});
  }

  void send_error_and_close(ErrorCode code, const std::string& message) {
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

  void handle(proto::RawMessage raw, std::uint64_t receive_us) {
    switch (state_) {
      case State::kHandshake:
        return on_hello(raw);
      case State::kConfirming:
        return on_confirmed(std::move(raw), receive_us);
      case State::kUp:
        return on_message(std::move(raw), receive_us);
      case State::kClosed:
        return;
    }
  }

  void on_hello(const proto::RawMessage& raw) {
    auto fail = [&](ErrorCode code, const std::string& why) {
      c_->error(code);
      bump(c_->handshake_failures);
      spdlog::warn("{}: handshake refused: {}", peer_, why);
      send_error_and_close(code, "handshake: " + why);
    };
    if (raw.header.type != proto::MessageType::kHello) {
      return fail(ErrorCode::kInvalidArgument,
                  std::string("expected hello, got ") + std::string(proto::to_string(raw.header.type)));
    }
    auto hello = proto::parse_hello(raw.payload);
    if (!hello) return fail(hello.error().code, hello.error().message);
    if (auto s = link::check_hello(*hello); !s) return fail(s.error().code, s.error().message);
    if (hello->role == proto::Role::kHost) {
      if (!link::has_capability(hello->capabilities, link::kCapabilityOperator)) {
        return fail(ErrorCode::kInvalidArgument, "hello.role: \"host\" is only accepted with capability \"operator\"");
      }
      operator_ = true;
    }
    robot_ = hello->robot_name;
    proto::HelloAck ack;
    ack.role = proto::Role::kHost;
    ack.robot_name = srv_.cfg.name;
    ack.capabilities = {std::string(link::kCapabilityTasks), "detections", "similarity"};
    if (link::has_capability(hello->capabilities, link::kCapabilityTagPoly1305)) {
      ack.capabilities.emplace_back(link::kCapabilityTagPoly1305);  // take the offer: cheaper on the Pi
    }
    const bool poly = link::session_uses_poly1305(hello->capabilities, ack.capabilities);
    ack.nonce = proto::make_nonce();
    ack.peer_nonce = hello->nonce;
    send_msg(ack);
    auto keys = link::session_codec_keys(srv_.cfg.psk, hello->nonce, ack.nonce, poly, link::HandshakeRole::kResponder);
    if (!keys) return fail(keys.error().code, keys.error().message);
    tag_ = keys->tag;
    auto enc = proto::Encoder::create({0, keys->send, 0, {}, keys->tag});
    auto dec = proto::Decoder::create({srv_.cfg.max_payload, keys->receive, nullptr, keys->tag});
    if (!enc || !dec) return fail(ErrorCode::kInternal, "session codec setup failed");
    if (decoder_.buffered() != 0) return fail(ErrorCode::kInvalidArgument, "data sent before the handshake answer");
    // The HelloAck still in tx_ was encoded with the PSK encoder: replacing the encoder now is fine.
    {
      std::lock_guard<std::mutex> lock(tx_mu_);
      encoder_ = std::move(*enc);
    }
    decoder_ = std::move(*dec);
    state_ = State::kConfirming;
  }

  void on_confirmed(proto::RawMessage raw, std::uint64_t receive_us) {
    state_ = State::kUp;
    bump(c_->sessions_up);
    watchdog_.start(now_us());
    if (!operator_) {
      auto det = srv_.factory();
      auto jpeg = image::JpegDecoder::create(srv_.cfg.jpeg_limits);
      if (!det || !jpeg) {
        const Error e = !det ? det.error() : jpeg.error();
        spdlog::error("robot '{}': cannot create its detector: {}", robot_, e.describe());
        return send_error_and_close(ErrorCode::kInternal, "host cannot create a detector: " + e.message);
      }
      auto w = std::make_shared<Worker>();
      w->detector = std::move(*det);
      w->jpeg.emplace(std::move(*jpeg));
      w->similarity = srv_.cfg.similarity;
      w->counters = c_;
      w->observer = srv_.observer;
      w->robot = robot_;
      std::weak_ptr<Session> weak = shared_from_this();
      auto exec = srv_.net;
      w->deliver = [weak, exec, wp = w.get()](Reply r) {
        auto s = weak.lock();
        if (!s) return;
        s->deliver_reply(std::move(r), wp->last_send_us);
        // The network thread owns sessions: if this was the last reference, release it there.
        if (s.use_count() == 1) asio::post(exec, [s = std::move(s)] {});
      };
      worker_ = w;
      {
        std::lock_guard<std::mutex> lock(srv_.workers->mu);
        ++srv_.workers->live;
      }
      std::thread([w, reg = srv_.workers] {
        w->run();
        std::lock_guard<std::mutex> lock(reg->mu);
        --reg->live;
        reg->cv.notify_all();
      }).detach();
      // One session per robot name: a reconnecting robot replaces its half-dead old session.
      if (auto old = srv_.robots[robot_].lock(); old && old.get() != this) old->close("replaced by a new connection");
      srv_.robots[robot_] = weak;
      spdlog::info("robot '{}' connected from {} (detector: {}, {} tags)", robot_, peer_, w->detector->name(),
                   srv_.cfg.psk.empty() ? std::string_view("no") : proto::to_string(tag_));
      if (auto it = srv_.robot_tasks.find(robot_); it != srv_.robot_tasks.end()) {
        send_task(it->second);
      } else if (srv_.default_task) {
        send_task(*srv_.default_task);
      }
    } else {
      spdlog::info("operator connected from {} for robot '{}'", peer_, robot_);
    }
    on_message(std::move(raw), receive_us);
  }

  void on_message(proto::RawMessage raw, std::uint64_t receive_us) {
    watchdog_.on_receive(now_us());
    const auto type = raw.header.type;
    if (type == proto::MessageType::kHeartbeat) return;
    if (type == proto::MessageType::kFrame && !operator_) {
      ++frames_received_;
      bump(c_->frames_received);
      FrameJob job{raw.header.sequence, std::move(raw.payload), receive_us};
      if (!worker_) return;
      bool dropped = false;
      const auto route = worker_->push(std::move(job), srv_.budget.get(), dropped);
      if (dropped) {
        worker_->dropped.fetch_add(1, std::memory_order_relaxed);
        bump(c_->frames_dropped);
      }
      if (route == Worker::Route::kHandOff) bump(c_->frames_handed_off);
      if (route == Worker::Route::kInline) {
        // Leader/follower: this pool thread runs the inference itself, right after this handler
        // returns and leaves the strand (defer = this thread's own queue, no wake-up); another
        // pool thread carries on with the I/O meanwhile. Saves the wake-up of the worker thread.
        asio::defer(srv_.io.get_executor(), [w = worker_, budget = srv_.budget] { w->run_inline(*budget); });
      }
      return;
    }
    auto parsed = proto::parse_message(type, raw.payload);
    if (!parsed) return on_decode_error(parsed.error());
    if (auto* tm = std::get_if<proto::TelemetryMsg>(&*parsed); tm && !operator_) {
      bump(c_->telemetry_received);
      if (srv_.observer) srv_.observer->on_telemetry(robot_, *tm);
      if (tm->fsm_state != fsm_state_) {
        spdlog::info("robot '{}': {} -> {}", robot_, fsm_state_.empty() ? "?" : fsm_state_, tm->fsm_state);
        fsm_state_ = tm->fsm_state;
      }
      return;
    }
    if (auto* task = std::get_if<proto::TaskMsg>(&*parsed); task && operator_) {
      bump(c_->operator_tasks);
      const Status s = srv_.deliver_task(robot_, *task);
      send_msg(s ? proto::ErrorMsg{ErrorCode::kOk,
                                   "task " + std::to_string(task->task_id) + " sent to robot '" + robot_ + "'"}
                 : proto::ErrorMsg{s.error().code, s.error().message});
      return;
    }
    if (auto* err = std::get_if<proto::ErrorMsg>(&*parsed)) {
      spdlog::warn("{} '{}' reported {}: {}", operator_ ? "operator" : "robot", robot_, to_string(err->code),
                   err->message);
      return;
    }
    on_decode_error(make_error(ErrorCode::kUnknownType, std::string("unexpected ") +
                                                            std::string(proto::to_string(type)) + " from " +
                                                            (operator_ ? "an operator" : "a robot")));
  }

  // Network thread: encodes under the write lock (the encoder's sequence numbers and the socket
  // are shared with the worker's deliver_reply) and queues.
  template <typename M>
  void send_msg(const M& msg) {
    if (state_ == State::kClosed) return;
    bool full = false;
    {
      std::lock_guard<std::mutex> lock(tx_mu_);
      if (closed_) return;
      full = !enqueue_locked(proto::encode_message(encoder_, msg), -1);
    }
    if (full) close("peer is not reading its replies (send queue full)");
  }

  // tx_mu_ held. False when the queue is full (the caller closes the session).
  bool enqueue_locked(std::vector<std::uint8_t> bytes, std::int64_t measure_from_us) {
    if (bytes.empty()) return true;
    if (tx_.size() >= kMaxSendQueue) {
      c_->error(ErrorCode::kTooLarge);
      return false;
    }
    tx_.push_back({std::move(bytes), measure_from_us});
    if (!writing_) write_next_locked();
    return true;
  }

  // tx_mu_ held, network thread (asio's socket operations belong to it). std::deque::push_back
  // keeps references valid, so the worker may queue behind the element being written.
  void write_next_locked() {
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
      if (self->tx_.front().measure_from_us >= 0 && self->worker_) {
        self->worker_->last_send_us.store(static_cast<std::uint64_t>(now_us() - self->tx_.front().measure_from_us));
      }
      self->tx_.pop_front();
      self->write_next_locked();
    });
  }

  // Any thread: close on the network thread.
  void post_close(std::string why) {
    asio::post(srv_.net, [self = shared_from_this(), why = std::move(why)] { self->close(why); });
  }

  struct Out {
    std::vector<std::uint8_t> bytes;
    std::int64_t measure_from_us;
  };

  Server::Impl& srv_;
  std::shared_ptr<Counters> c_;
  tcp::socket socket_;
  asio::steady_timer timer_;
  std::uint64_t id_;
  std::string peer_;
  State state_ = State::kHandshake;
  bool operator_ = false;
  std::string robot_;
  proto::Encoder encoder_;
  proto::Decoder decoder_;
  link::Watchdog watchdog_;
  std::int64_t accepted_us_ = 0;
  std::int64_t partial_since_us_ = -1;
  std::vector<std::uint8_t> rx_ = std::vector<std::uint8_t>(kReadChunk);
  std::mutex tx_mu_;  // guards encoder_, tx_, writing_, closed_ and writes to socket_
  std::deque<Out> tx_;
  bool writing_ = false;  // an async_write (or a reserved rest of a worker's write) is in flight
  bool closed_ = false;   // state_ == kClosed, readable by the worker under tx_mu_
  std::shared_ptr<Worker> worker_;
  proto::TagAlgorithm tag_ = proto::TagAlgorithm::kHmacSha256;
  std::uint64_t frames_received_ = 0;
  std::atomic<std::uint64_t> detections_sent_{0};  // the worker counts too
  std::atomic<std::uint64_t> errors_{0};
  std::uint32_t task_id_ = 0;
  std::string fsm_state_;
};

void Server::Impl::accept() {
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (!acceptor.is_open()) return;
    if (ec) {
      spdlog::warn("accept: {}", ec.message());
      return accept();
    }
    bump(counters->connections_accepted);
    if (connections.size() >= cfg.max_sessions) {
      bump(counters->connections_refused);
      spdlog::warn("refusing {}: {} sessions already (link.max_sessions)", describe(socket), connections.size());
      auto enc = proto::Encoder::create({0, cfg.psk, 0, {}});
      if (enc) {
        auto bytes = proto::encode_message(*enc, proto::ErrorMsg{ErrorCode::kUnsupported, "server full"});
        boost::system::error_code ignore;
        socket.non_blocking(true, ignore);
        asio::write(socket, asio::buffer(bytes), ignore);
      }
      return accept();
    }
    counters->active_connections.fetch_add(1, std::memory_order_relaxed);
    const std::uint64_t id = next_id++;
    auto s = std::make_shared<Session>(*this, std::move(socket), id);
    connections[id] = s;
    s->start();
    accept();
  });
}

Status Server::Impl::deliver_task(const std::string& robot, const proto::TaskMsg& task) {
  auto it = robots.find(robot);
  auto s = it == robots.end() ? nullptr : it->second.lock();
  if (!s || s->state() != Session::State::kUp) {
    return make_error(ErrorCode::kNotFound, "no robot named '" + robot + "' is connected");
  }
  robot_tasks[robot] = task;
  s->send_task(task);
  return {};
}

void Server::Impl::close_all() {
  boost::system::error_code ignore;
  acceptor.close(ignore);
  auto all = connections;  // close() erases from the map
  for (auto& [id, weak] : all) {
    if (auto s = weak.lock()) s->close("server shutting down");
  }
  guard.reset();
}

Result<std::unique_ptr<Server>> Server::create(ServerConfig config, DetectorFactory detectors) {
  if (auto s = validate(config); !s) return s.error();
  if (!detectors) return make_error(ErrorCode::kInvalidArgument, "server: a detector factory is required");
  auto impl = std::make_unique<Impl>(std::move(config));
  impl->factory = std::move(detectors);
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() { stop(); }

void Server::set_observer(std::shared_ptr<ServerObserver> observer) {
  if (!impl_->running.load()) impl_->observer = std::move(observer);
}

Status Server::start() {
  Impl& d = *impl_;
  if (d.running.load()) return {};
  boost::system::error_code ec;
  const tcp::endpoint ep(asio::ip::make_address(d.cfg.bind_address, ec), d.cfg.port);
  if (ec) return make_error(ErrorCode::kInvalidArgument, "link.bind: " + ec.message());
  d.acceptor.open(ep.protocol(), ec);
  if (!ec) d.acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) d.acceptor.bind(ep, ec);
  if (!ec) d.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    return make_error(ErrorCode::kIo, "link: cannot listen on " + d.cfg.bind_address + ":" +
                                          std::to_string(d.cfg.port) + ": " + ec.message());
  }
  d.bound_port.store(d.acceptor.local_endpoint().port());
  d.guard.emplace(d.io.get_executor());
  d.running.store(true);
  d.accept();
  for (std::size_t i = 0; i < d.cfg.io_threads; ++i) {
    d.threads.emplace_back([&d] {
      for (;;) {
        try {
          d.io.run();
          return;
        } catch (const std::exception& e) {
          // Handlers are written not to throw; if one does, log it and keep serving the others.
          spdlog::error("link server: handler threw: {}", e.what());
        }
      }
    });
  }
  spdlog::info("link: listening on {}:{} ({})", d.cfg.bind_address, d.bound_port.load(),
               d.cfg.psk.empty() ? "UNSIGNED: development only" : "authenticated with the pre-shared key");
  return {};
}

void Server::stop() noexcept {
  Impl& d = *impl_;
  if (!d.running.exchange(false)) return;
  asio::post(d.net, [&d] { d.close_all(); });
  for (auto& t : d.threads) t.join();
  d.threads.clear();
  // Workers finish their current frame and exit (their replies are dropped: the io is done).
  std::unique_lock<std::mutex> lock(d.workers->mu);
  d.workers->cv.wait_for(lock, std::chrono::seconds(30), [&] { return d.workers->live == 0; });
}

std::uint16_t Server::port() const noexcept { return impl_->bound_port.load(); }

void Server::set_default_task(proto::TaskMsg task) {
  auto d = impl_;
  asio::post(d->net, [d, task = std::move(task)] {
    d->default_task = task;
    for (auto& [name, weak] : d->robots) {
      auto s = weak.lock();
      if (s && d->robot_tasks.find(name) == d->robot_tasks.end()) s->send_task(task);
    }
  });
}

std::future<Status> Server::send_task(std::string robot, proto::TaskMsg task) {
  auto promise = std::make_shared<std::promise<Status>>();
  auto fut = promise->get_future();
  if (!impl_->running.load()) {
    promise->set_value(make_error(ErrorCode::kUnsupported, "server is not running"));
    return fut;
  }
  auto d = impl_;
  asio::post(d->net, [d, promise, robot = std::move(robot), task = std::move(task)] {
    promise->set_value(d->deliver_task(robot, task));
  });
  return fut;
}

ServerStats Server::stats() const {
  const Counters& c = *impl_->counters;
  auto g = [](const Counter& x) { return x.load(std::memory_order_relaxed); };
  ServerStats s;
  s.connections_accepted = g(c.connections_accepted);
  s.connections_refused = g(c.connections_refused);
  s.sessions_up = g(c.sessions_up);
  s.sessions_closed = g(c.sessions_closed);
  s.active_connections = g(c.active_connections);
  s.live_session_objects = g(c.live_session_objects);
  s.handshake_failures = g(c.handshake_failures);
  s.handshake_timeouts = g(c.handshake_timeouts);
  s.slow_peer_timeouts = g(c.slow_peer_timeouts);
  s.heartbeat_timeouts = g(c.heartbeat_timeouts);
  s.protocol_errors = g(c.protocol_errors);
  for (std::size_t i = 0; i < s.errors_by_code.size(); ++i) s.errors_by_code[i] = g(c.by_code[i]);
  s.frames_received = g(c.frames_received);
  s.frames_processed = g(c.frames_processed);
  s.frames_inline = g(c.frames_inline);
  s.frames_handed_off = g(c.frames_handed_off);
  s.frames_dropped = g(c.frames_dropped);
  s.jpeg_errors = g(c.jpeg_errors);
  s.detector_errors = g(c.detector_errors);
  s.detections_sent = g(c.detections_sent);
  s.tasks_sent = g(c.tasks_sent);
  s.operator_tasks = g(c.operator_tasks);
  s.telemetry_received = g(c.telemetry_received);
  return s;
}

std::vector<SessionInfo> Server::sessions() const {
  if (!impl_->running.load()) return {};
  auto d = impl_;
  auto promise = std::make_shared<std::promise<std::vector<SessionInfo>>>();
  auto fut = promise->get_future();
  asio::post(d->net, [d, promise] {
    std::vector<SessionInfo> out;
    for (auto& [id, weak] : d->connections) {
      if (auto s = weak.lock()) out.push_back(s->info());
    }
    promise->set_value(std::move(out));
  });
  if (fut.wait_for(std::chrono::seconds(5)) != std::future_status::ready) return {};
  return fut.get();
}

}  // namespace grasp::host_link
