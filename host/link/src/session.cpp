// Session: one connection's lifecycle, reading, the responder handshake (session::Responder),
// heartbeats and timeouts, and the messages of a robot or an operator. Network strand.
#include "session.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <variant>

#include "grasp/session/codecs.hpp"

namespace grasp::host_link {
namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using detail::now_us;

namespace {

constexpr std::size_t kReadChunk = std::size_t{64} * 1024;
constexpr std::uint8_t kServerLinkId = 0;

session::ResponderConfig responder_config(const ServerConfig& cfg) {
  session::ResponderConfig r;
  r.name = cfg.name;
  r.keys = cfg.keys;
  r.psk = cfg.psk;
  r.timeout_ms = cfg.handshake_timeout_ms;
  return r;
}

}  // namespace

Session::Session(Server::Impl& srv, tcp::socket socket, std::uint64_t id)
    : srv_(srv),
      c_(srv.counters),
      socket_(std::move(socket)),
      timer_(srv.net),
      id_(id),
      peer_(detail::describe(socket_)),
      responder_(responder_config(srv.cfg), now_us()),
      watchdog_(srv.cfg.heartbeat),
      rx_(kReadChunk) {
  c_->add(&ServerStats::live_session_objects);
}

Session::~Session() { c_->sub(&ServerStats::live_session_objects); }

Session::State Session::state() const noexcept {
  if (closed_state_) return State::kClosed;
  switch (responder_.state()) {
    case session::Responder::State::kConfirming:
      return State::kConfirming;
    case session::Responder::State::kUp:
      return State::kUp;
    case session::Responder::State::kAwaitingHello:
    case session::Responder::State::kFailed:
      break;
  }
  return State::kHandshake;
}

void Session::start() {
  boost::system::error_code ignore;
  socket_.set_option(tcp::no_delay(true), ignore);
  auto codecs = session::hello_codecs(kServerLinkId, responder_.error_key());
  if (!codecs) return close("codec setup failed");
  encoder_ = std::move(codecs->encoder);
  decoder_ = std::move(codecs->decoder);
  schedule_tick();
  read();
}

void Session::close(const std::string& why) {
  if (closed_state_) return;
  const bool was_up = responder_.up();
  closed_state_ = true;
  {
    // Under the write lock: the runner never writes to a closed (and maybe reused) descriptor.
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
  leave_pending();
  if (authenticated_) {
    authenticated_ = false;
    --srv_.authenticated;
    c_->sub(&ServerStats::authenticated_sessions);
  }
  c_->sub(&ServerStats::active_connections);
  c_->add(&ServerStats::sessions_closed);
  if (was_up) {
    spdlog::info("{} '{}' ({}) disconnected: {}", operator_ ? "operator" : "robot", robot_, peer_, why);
  } else {
    spdlog::debug("connection {} closed: {}", peer_, why);
  }
}

void Session::send_task(const proto::TaskMsg& task) {
  if (!responder_.up() || closed_state_ || operator_) return;
  task_id_ = task.task_id;
  if (worker_) worker_->set_goal(task.goal, task.task_id);
  c_->add(&ServerStats::tasks_sent);
  send_msg(task);
  spdlog::info("robot '{}': task {} sent: \"{}\" ({} groups)", robot_, task.task_id, task.goal.instruction,
               task.goal.groups.size());
}

SessionInfo Session::info() const {
  SessionInfo i;
  i.robot = robot_;
  i.operator_connection = operator_;
  i.up = state() == State::kUp;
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

void Session::schedule_tick() {
  const std::int64_t tick_us = std::clamp<std::int64_t>(srv_.cfg.heartbeat.period_ms * 250, 2'000, 50'000);
  timer_.expires_after(std::chrono::microseconds(tick_us));
  timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
    if (ec || self->closed_state_) return;
    self->on_tick();
  });
}

void Session::on_tick() {
  const std::int64_t t = now_us();
  if (responder_.expired(t)) {
    c_->add(&ServerStats::handshake_timeouts);
    return close("handshake not completed within " + std::to_string(srv_.cfg.handshake_timeout_ms) + " ms");
  }
  if (partial_since_us_ >= 0 && t - partial_since_us_ > srv_.cfg.frame_timeout_ms * 1000) {
    c_->add(&ServerStats::slow_peer_timeouts);
    spdlog::warn("{}: frame incomplete after {} ms (slow peer), closing", peer_, srv_.cfg.frame_timeout_ms);
    return close("slow peer: frame incomplete after " + std::to_string(srv_.cfg.frame_timeout_ms) + " ms");
  }
  if (responder_.up()) {
    if (watchdog_.lost(t)) {
      c_->add(&ServerStats::heartbeat_timeouts);
      return close("no message for " + std::to_string((t - watchdog_.last_rx_us()) / 1000) + " ms");
    }
    if (watchdog_.heartbeat_due(t)) {
      send_msg(proto::HeartbeatMsg{static_cast<std::uint64_t>(t - responder_.accepted_us())});
    }
  }
  schedule_tick();
}

void Session::read() {
  socket_.async_read_some(asio::buffer(rx_), [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
    if (self->closed_state_) return;
    if (ec) return self->close(ec == asio::error::eof ? std::string("peer closed") : "read: " + ec.message());
    self->on_bytes(n);
  });
}

void Session::on_bytes(std::size_t n) {
  if (state() == State::kHandshake && !keep_hello_bytes(n)) return;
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
      if (closed_state_) return;
    }
  }
  if (decoder_.buffered() == 0) {
    partial_since_us_ = -1;
  } else if (completed || partial_since_us_ < 0) {
    partial_since_us_ = t;
  }
  read();
}

void Session::on_decode_error(const Error& e) {
  c_->error(e.code);
  const std::uint64_t errors = errors_.fetch_add(1, std::memory_order_relaxed) + 1;
  if (!responder_.up()) {
    responder_.fail();
    c_->add(&ServerStats::handshake_failures);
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

void Session::handle(proto::RawMessage raw, std::uint64_t receive_us) {
  switch (state()) {
    case State::kHandshake:
      return on_hello();
    case State::kConfirming:
      return on_confirmed(std::move(raw), receive_us);
    case State::kUp:
      return on_message(std::move(raw), receive_us);
    case State::kClosed:
      return;
  }
}

void Session::refuse_handshake(ErrorCode code, const std::string& why) {
  responder_.fail();
  c_->error(code);
  c_->add(&ServerStats::handshake_failures);
  spdlog::warn("{}: handshake refused: {}", peer_, why);
  send_error_and_close(code, "handshake: " + why);
}

void Session::on_confirmed(proto::RawMessage raw, std::uint64_t receive_us) {
  responder_.on_confirmed();
  leave_pending();
  c_->add(&ServerStats::sessions_up);
  watchdog_.start(now_us());
  if (operator_) {
    spdlog::info("operator connected from {} for robot '{}'", peer_, robot_);
  } else if (!name_free_on_up() || !start_robot()) {
    return;
  }
  on_message(std::move(raw), receive_us);
}

// A robot's session came up: its worker, its registration under its name, its task.
bool Session::start_robot() {
  auto det = srv_.factory();
  auto jpeg = image::JpegDecoder::create(srv_.cfg.jpeg_limits);
  if (!det || !jpeg) {
    const Error e = !det ? det.error() : jpeg.error();
    spdlog::error("robot '{}': cannot create its detector: {}", robot_, e.describe());
    send_error_and_close(ErrorCode::kInternal, "host cannot create a detector: " + e.message);
    return false;
  }
  auto w = std::make_shared<detail::Worker>();
  w->detector = std::move(*det);
  w->jpeg.emplace(std::move(*jpeg));
  w->similarity = srv_.cfg.similarity;
  w->counters = c_;
  w->observer = srv_.observer;
  w->robot = robot_;
  worker_ = w;
  start_worker();
  // One session per robot name (name_free_on_up: an old one left is dead).
  if (auto old = srv_.robots[robot_].lock(); old && old.get() != this) old->close("replaced by a new connection");
  srv_.robots[robot_] = weak_from_this();
  spdlog::info("robot '{}' connected from {} (detector: {}, {} tags)", robot_, peer_, w->detector->name(),
               responder_.config().keys.is_unsigned() ? std::string_view("no") : proto::to_string(tag_));
  if (auto it = srv_.robot_tasks.find(robot_); it != srv_.robot_tasks.end()) {
    send_task(it->second);
  } else if (srv_.default_task) {
    send_task(*srv_.default_task);
  }
  return true;
}

// worker_'s reply path and its detached thread (counted in the server's WorkerRegistry).
void Session::start_worker() {
  std::weak_ptr<Session> weak = shared_from_this();
  auto exec = srv_.net;
  worker_->deliver = [weak, exec, wp = worker_.get()](detail::Reply r) {
    auto s = weak.lock();
    if (!s) return;
    s->deliver_reply(std::move(r), wp->last_send_us);
    // The network strand owns sessions: if this was the last reference, release it there.
    if (s.use_count() == 1) asio::post(exec, [s = std::move(s)] {});
  };
  {
    std::lock_guard<std::mutex> lock(srv_.workers->mu);
    ++srv_.workers->live;
  }
  std::thread([w = worker_, reg = srv_.workers] {
    w->run();
    std::lock_guard<std::mutex> lock(reg->mu);
    --reg->live;
    reg->cv.notify_all();
  }).detach();
}

void Session::on_message(proto::RawMessage raw, std::uint64_t receive_us) {
  watchdog_.on_receive(now_us());
  const auto type = raw.header.type;
  if (type == proto::MessageType::kHeartbeat) return;
  if (type == proto::MessageType::kFrame && !operator_) return on_frame(std::move(raw), receive_us);
  auto parsed = proto::parse_message(type, raw.payload);
  if (!parsed) return on_decode_error(parsed.error());
  if (auto* tm = std::get_if<proto::TelemetryMsg>(&*parsed); tm && !operator_) return on_telemetry(*tm);
  if (auto* task = std::get_if<proto::TaskMsg>(&*parsed); task && operator_) return on_operator_task(*task);
  if (auto* err = std::get_if<proto::ErrorMsg>(&*parsed)) {
    spdlog::warn("{} '{}' reported {}: {}", operator_ ? "operator" : "robot", robot_, to_string(err->code),
                 err->message);
    return;
  }
  on_decode_error(make_error(ErrorCode::kUnknownType, std::string("unexpected ") + std::string(proto::to_string(type)) +
                                                          " from " + (operator_ ? "an operator" : "a robot")));
}

void Session::on_frame(proto::RawMessage raw, std::uint64_t receive_us) {
  ++frames_received_;
  c_->add(&ServerStats::frames_received);
  detail::FrameJob job{raw.header.sequence, std::move(raw.payload), receive_us};
  if (!worker_) return;
  bool dropped = false;
  const auto route = worker_->push(std::move(job), srv_.budget.get(), dropped);
  if (dropped) {
    worker_->dropped.fetch_add(1, std::memory_order_relaxed);
    c_->add(&ServerStats::frames_dropped);
  }
  if (route == detail::Worker::Route::kHandOff) c_->add(&ServerStats::frames_handed_off);
  if (route == detail::Worker::Route::kInline) {
    // Leader/follower: this pool thread runs the inference itself, right after this handler
    // returns and leaves the strand (defer = this thread's own queue, no wake-up); another pool
    // thread carries on with the I/O meanwhile. Saves the wake-up of the worker thread.
    asio::defer(srv_.io.get_executor(), [w = worker_, budget = srv_.budget] { w->run_inline(*budget); });
  }
}

void Session::on_telemetry(const proto::TelemetryMsg& tm) {
  c_->add(&ServerStats::telemetry_received);
  if (srv_.observer) srv_.observer->on_telemetry(robot_, tm);
  if (tm.fsm_state != fsm_state_) {
    spdlog::info("robot '{}': {} -> {}", robot_, fsm_state_.empty() ? "?" : fsm_state_, tm.fsm_state);
    fsm_state_ = tm.fsm_state;
  }
}

void Session::on_operator_task(const proto::TaskMsg& task) {
  c_->add(&ServerStats::operator_tasks);
  const Status s = srv_.deliver_task(robot_, task);
  send_msg(
      s ? proto::ErrorMsg{ErrorCode::kOk, "task " + std::to_string(task.task_id) + " sent to robot '" + robot_ + "'"}
        : proto::ErrorMsg{s.error().code, s.error().message});
}

}  // namespace grasp::host_link
