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
  if (slots_) srv_.service->close(*slots_);
  slots_.reset();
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
    if (!operator_ && srv_.observer) srv_.observer->on_session_down(robot_, why);
  } else {
    spdlog::debug("connection {} closed: {}", peer_, why);
  }
}

void Session::send_task(const proto::TaskMsg& task) {
  if (!responder_.up() || closed_state_ || operator_) return;
  task_id_ = task.task_id;
  if (slots_) srv_.service->set_goal(*slots_, task.goal, task.task_id);
  c_->add(&ServerStats::tasks_sent);
  send_msg(task);
  if (srv_.observer) srv_.observer->on_task(robot_, task);
  spdlog::info("robot '{}': task {} sent: \"{}\" ({} groups)", robot_, task.task_id, task.goal.instruction,
               task.goal.groups.size());
}

SessionInfo Session::info() const {
  SessionInfo i;
  i.robot = robot_;
  i.operator_connection = operator_;
  i.up = state() == State::kUp;
  i.frames_received = frames_received_;
  if (slots_) {
    i.frames_processed = slots_->processed.load();
    i.frames_dropped = slots_->dropped.load();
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

// A robot's session came up: its slots in the detector service, its registration under its
// name, its task. The reply path holds the session weakly: a closed session's late reply is
// dropped, and the last reference, if a worker holds it, is released on the network strand.
bool Session::start_robot() {
  std::weak_ptr<Session> weak = shared_from_this();
  auto exec = srv_.net;
  slots_ = srv_.service->open(robot_, [weak, exec](detail::Reply r, std::atomic<std::uint64_t>& last_send_us) {
    auto s = weak.lock();
    if (!s) return;
    s->deliver_reply(std::move(r), last_send_us);
    if (s.use_count() == 1) asio::post(exec, [s = std::move(s)] {});
  });
  // One session per robot name (name_free_on_up: an old one left is dead).
  if (auto old = srv_.robots[robot_].lock(); old && old.get() != this) old->close("replaced by a new connection");
  srv_.robots[robot_] = weak_from_this();
  if (srv_.observer) srv_.observer->on_session_up(robot_);
  spdlog::info("robot '{}' connected from {} (detector: {}, {} tags)", robot_, peer_, srv_.service->detector_name(),
               responder_.config().keys.is_unsigned() ? std::string_view("no") : proto::to_string(tag_));
  if (auto it = srv_.robot_tasks.find(robot_); it != srv_.robot_tasks.end()) {
    send_task(it->second);
  } else if (srv_.default_task) {
    send_task(*srv_.default_task);
  }
  return true;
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
  if (!slots_) return;
  srv_.service->push(slots_, detail::FrameJob{raw.header.sequence, std::move(raw.payload), receive_us});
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
