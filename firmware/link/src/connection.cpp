// Client::Impl: connecting, the handshake (driving session::Initiator), heartbeats and loss
// detection, reconnects with backoff, and stopping. All on the link thread.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "client_impl.hpp"
#include "grasp/session/codecs.hpp"

namespace grasp::link {
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {
constexpr std::size_t kReadChunk = std::size_t{64} * 1024;  // <= 64 KiB per feed never hits the Decoder's limit
}  // namespace

Client::Impl::Impl(ClientConfig c, ClientHooks h)
    : cfg(std::move(c)),
      hooks(std::move(h)),
      tx(io, socket, gen, st, [this](const std::string& why) { drop(why); }),
      initiator(session::InitiatorConfig{proto::Role::kFirmware, cfg.robot_name, cfg.capabilities, cfg.psk,
                                         cfg.handshake_timeout_ms}),
      watchdog(cfg.heartbeat),
      backoff(cfg.backoff),
      rx_buf(kReadChunk) {}

double Client::Impl::uniform() {
  if (cfg.uniform01) return cfg.uniform01();
  return std::uniform_real_distribution<double>(0.0, 1.0)(rng);
}

void Client::Impl::connect() {
  if (state == State::kStopped) return;
  state = State::kConnecting;
  const std::uint64_t g = ++gen;
  st.add(&ClientStats::connect_attempts);
  deadline.expires_after(std::chrono::milliseconds(cfg.connect_timeout_ms));
  deadline.async_wait([this, g](boost::system::error_code ec) {
    if (ec || g != gen || state != State::kConnecting) return;
    boost::system::error_code ignore;
    resolver.cancel();
    socket.close(ignore);  // the pending connect completes with operation_aborted
  });
  resolver.async_resolve(cfg.host, std::to_string(cfg.port),
                         [this, g](boost::system::error_code ec, const tcp::resolver::results_type& results) {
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

void Client::Impl::fail_connect(const std::string& why) {
  st.add(&ClientStats::connect_failures);
  spdlog::debug("link: {}:{} {}", cfg.host, cfg.port, why);
  schedule_retry();
}

void Client::Impl::schedule_retry() {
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

void Client::Impl::close_socket() {
  backoff_reset_at_us = -1;
  tx.close();
  deadline.cancel();
  tick.cancel();
  errors_this_connection = 0;
  if (up.exchange(false)) {
    st.add(&ClientStats::disconnects);
    if (hooks.on_link_change) hooks.on_link_change(false);
  }
}

void Client::Impl::drop(const std::string& why) {
  if (state == State::kStopped) return;
  if (state == State::kHandshake) {
    st.add(&ClientStats::handshake_failures);
    initiator.fail();
  }
  spdlog::warn("link: connection to {}:{} lost: {}", cfg.host, cfg.port, why);
  schedule_retry();
}

void Client::Impl::begin_handshake() {
  deadline.cancel();
  boost::system::error_code ignore;
  socket.set_option(tcp::no_delay(true), ignore);
  state = State::kHandshake;
  auto codecs = session::handshake_codecs(cfg.link_id, cfg.psk, cfg.max_payload);
  if (!codecs) return drop("codec setup failed");
  tx.open(std::move(codecs->encoder));
  decoder = std::move(codecs->decoder);
  const std::int64_t t = now();
  tx.enqueue(initiator.begin(t));
  const std::uint64_t g = gen;
  deadline.expires_after(std::chrono::microseconds(initiator.deadline_us() - t));
  deadline.async_wait([this, g](boost::system::error_code ec) {
    if (ec || g != gen || state != State::kHandshake) return;
    drop("handshake timed out after " + std::to_string(cfg.handshake_timeout_ms) + " ms");
  });
  read();
}

void Client::Impl::on_handshake_message(const proto::Message& m, proto::MessageType type) {
  if (type == proto::MessageType::kError) st.add(&ClientStats::errors_received);
  auto est = initiator.on_message(m);
  if (!est) return drop(est.error().describe());
  session_up(*est);
}

void Client::Impl::session_up(const session::Established& est) {
  auto codecs = session::session_codecs(cfg.link_id, est.keys, cfg.max_payload);
  if (!codecs) return drop("session codec setup failed");
  if (decoder.buffered() != 0) return drop("handshake: peer sent data before the session key was confirmed");
  decoder = std::move(codecs->decoder);
  deadline.cancel();
  state = State::kUp;
  thread_restarts_in_row = 0;
  const std::int64_t t = now();
  backoff_reset_at_us = t + cfg.heartbeat.period_ms * 1000 * cfg.heartbeat.miss_limit;
  watchdog.start(t);
  last_rx_us.store(t, std::memory_order_relaxed);
  tx.go_up(std::move(codecs->encoder));
  send_heartbeat();  // key confirmation (Initiator::confirmation): the host's session goes up on this
  tx.allow_direct_writes();
  up.store(true, std::memory_order_release);
  if (hooks.on_link_change) hooks.on_link_change(true);
  sessions.fetch_add(1, std::memory_order_relaxed);
  st.add(&ClientStats::sessions);
  tag.store(est.keys.tag, std::memory_order_relaxed);
  spdlog::info("link: connected to {}:{} as '{}' (host '{}', {} tags)", cfg.host, cfg.port, cfg.robot_name,
               est.ack.robot_name, cfg.psk.empty() ? std::string_view("no") : proto::to_string(est.keys.tag));
  schedule_tick();
}

void Client::Impl::schedule_tick() {
  const std::uint64_t g = gen;
  // A quarter period: loss is noticed at most period/4 late.
  tick.expires_after(std::chrono::microseconds(std::max<std::int64_t>(1000, watchdog.period_us() / 4)));
  tick.async_wait([this, g](boost::system::error_code ec) {
    if (ec || g != gen || state != State::kUp) return;
    on_tick();
  });
}

void Client::Impl::on_tick() {
  const std::int64_t t = now();
  if (backoff_reset_at_us >= 0 && t >= backoff_reset_at_us) {
    backoff.reset();
    backoff_reset_at_us = -1;
  }
  if (watchdog.lost(t)) {
    st.add(&ClientStats::heartbeat_timeouts);
    return drop("no message from the host for " + std::to_string((t - watchdog.last_rx_us()) / 1000) + " ms");
  }
  if (watchdog.heartbeat_due(t)) {
    send_heartbeat();
    std::optional<proto::TelemetryMsg> tm;
    {
      std::lock_guard<std::mutex> lock(telemetry_mu);
      tm.swap(telemetry);
    }
    if (tm) tx.enqueue(*tm);
  }
  schedule_tick();
}

void Client::Impl::send_heartbeat() {
  tx.enqueue(proto::HeartbeatMsg{static_cast<std::uint64_t>(std::max<std::int64_t>(0, now() - started_us))});
  st.add(&ClientStats::heartbeats_sent);
}

void Client::Impl::run_thread() {
  for (;;) {
    try {
      io.run();
      return;  // stop_on_thread released the work guard
    } catch (const std::exception& e) {
      if (!recover_thread(e.what())) return;
    } catch (...) {
      if (!recover_thread("unknown exception")) return;
    }
  }
}

bool Client::Impl::recover_thread(const std::string& what) {
  spdlog::error("link: thread stopped: {}", what);
  if (state == State::kStopped) return false;
  if (state == State::kHandshake) initiator.fail();
  boost::system::error_code ignore;
  resolver.cancel();
  retry.cancel();
  close_socket();  // the link is down for the loop (it holds) until a new session is up
  socket.close(ignore);
  ++gen;  // handlers still queued for the dropped connection see a stale generation
  state = State::kWaiting;
  if (++thread_restarts_in_row > cfg.max_thread_restarts) {
    spdlog::error("link: the link thread failed {} times in a row without a session: the link stays down",
                  thread_restarts_in_row);
    state = State::kStopped;
    failed.store(true, std::memory_order_relaxed);
    return false;
  }
  st.add(&ClientStats::thread_restarts);
  const int shift = std::min(thread_restarts_in_row - 1, 20);
  const std::int64_t delay_ms = std::min(cfg.thread_restart_max_delay_ms, cfg.thread_restart_delay_ms << shift);
  spdlog::warn("link: restarting the link thread in {} ms ({} of at most {} in a row)", delay_ms,
               thread_restarts_in_row, cfg.max_thread_restarts);
  const std::uint64_t g = gen;
  retry.expires_after(std::chrono::milliseconds(delay_ms));
  retry.async_wait([this, g](boost::system::error_code ec) {
    if (ec || g != gen || state != State::kWaiting) return;
    connect();
  });
  if (io.stopped()) io.restart();
  return true;
}

void Client::Impl::stop_on_thread() {
  state = State::kStopped;
  boost::system::error_code ignore;
  resolver.cancel();
  tx.close();
  deadline.cancel();
  tick.cancel();
  retry.cancel();
  if (up.exchange(false)) {
    st.add(&ClientStats::disconnects);
    if (hooks.on_link_change) hooks.on_link_change(false);
  }
  guard.reset();
}

}  // namespace grasp::link
