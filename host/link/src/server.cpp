// grasp-host's link server: its lifetime (start/stop), the accept loop and the public API. One
// connection is a Session (session.hpp); inference runs on the DetectorService
// (detector_service.hpp) that all sessions share.
#include "grasp/host_link/server.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <future>
#include <mutex>
#include <utility>

#include <boost/asio.hpp>

#include "grasp/session/admission.hpp"
#include "grasp/session/handshake.hpp"
#include "grasp/session/watchdog.hpp"
#include "server_impl.hpp"
#include "session.hpp"

namespace grasp::host_link {
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

Status validate(const ServerConfig& cfg) {
  auto bad = [](std::string m) { return Status(make_error(ErrorCode::kInvalidArgument, std::move(m))); };
  boost::system::error_code ec;
  asio::ip::make_address(cfg.bind_address, ec);
  if (ec) return bad("link.bind: not an IP address: \"" + cfg.bind_address + "\"");
  if (cfg.name.empty() || cfg.name.size() > proto::kMaxNameLength) return bad("link.name: must be 1..64 characters");
  if (cfg.keys.is_unsigned()) {
    if (auto s = session::validate_psk(cfg.psk, cfg.allow_unsigned); !s) return s;
  } else if (!cfg.psk.empty()) {
    return bad(
        "link.psk_hex: a shared key and per-robot keys (link.key_dir / link.master_key_file) exclude each other");
  }
  if (auto s = session::validate(session::AdmissionConfig{cfg.max_pending, cfg.max_pending_per_address}); !s) return s;
  if (cfg.max_sessions < 1 || cfg.max_sessions > 1024) {
    return bad("link.max_sessions: must be in [1, 1024], got " + std::to_string(cfg.max_sessions));
  }
  if (auto s = session::validate(cfg.heartbeat); !s) return s;
  if (cfg.handshake_timeout_ms < 1) return bad("link.handshake_timeout_ms: must be >= 1");
  if (cfg.frame_timeout_ms < 1) return bad("link.frame_timeout_ms: must be >= 1");
  if (cfg.max_payload < 1024) return bad("link.max_payload: must be >= 1024");
  if (cfg.max_errors_per_session < 1) return bad("link.max_errors_per_session: must be >= 1");
  if (cfg.io_threads < 1 || cfg.io_threads > 64) {
    return bad("link.io_threads: must be in [1, 64], got " + std::to_string(cfg.io_threads));
  }
  if (cfg.detector_workers < 1 || cfg.detector_workers > 64) {
    return bad("link.detector_workers: must be in [1, 64], got " + std::to_string(cfg.detector_workers));
  }
  return {};
}

std::string detail::describe(const tcp::socket& s) {
  boost::system::error_code ec;
  auto ep = s.remote_endpoint(ec);
  return ec ? std::string("?") : ep.address().to_string() + ":" + std::to_string(ep.port());
}

std::string detail::address_of(const tcp::socket& s) {
  boost::system::error_code ec;
  auto ep = s.remote_endpoint(ec);
  return ec ? std::string("?") : ep.address().to_string();
}

void Server::Impl::accept() {
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (!acceptor.is_open()) return;
    if (ec) {
      spdlog::warn("accept: {}", ec.message());
      return accept();
    }
    counters->add(&ServerStats::connections_accepted);
    const std::uint64_t id = next_id++;
    const std::string address = detail::address_of(socket);
    const auto decision = admission.on_connect(id, address);
    for (const std::uint64_t victim : decision.evict) {
      auto it = connections.find(victim);
      auto old = it == connections.end() ? nullptr : it->second.lock();
      counters->add(&ServerStats::pending_evicted);
      if (old) old->close("evicted: a newer connection needed its handshake slot (link.max_pending)");
    }
    if (!decision.admit) {
      // No key is known before a Hello: close without an answer.
      counters->add(&ServerStats::pending_refused);
      spdlog::warn("refusing {}: {} connections in the handshake already (link.max_pending)", detail::describe(socket),
                   admission.pending());
      boost::system::error_code ignore;
      socket.close(ignore);
      return accept();
    }
    counters->add(&ServerStats::active_connections);
    counters->add(&ServerStats::pending_connections);
    auto s = std::make_shared<Session>(*this, std::move(socket), id);
    connections[id] = s;
    s->start();
    accept();
  });
}

Status Server::Impl::deliver_task(const std::string& robot, const proto::TaskMsg& task) {
  // A query longer than the wire's label limit would make every answer unreadable on the robot.
  if (Status st = check_label_limits(task.goal); !st) return st;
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
  // The models load here, once, before anything is accepted (never on the network thread).
  detail::DetectorService::Options opt;
  opt.workers = impl->cfg.detector_workers;
  opt.jpeg_limits = impl->cfg.jpeg_limits;
  opt.similarity = impl->cfg.similarity;
  auto service = detail::DetectorService::create(opt, detectors, impl->counters);
  if (!service) return service.error();
  impl->service = std::move(*service);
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
  d.service->start(d.observer);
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
  spdlog::info("link: listening on {}:{} ({}; detector {} x{}, batch <= {})", d.cfg.bind_address, d.bound_port.load(),
               d.cfg.keys.is_unsigned() ? session::KeyRing::shared(d.cfg.psk).describe() : d.cfg.keys.describe(),
               d.service->detector_name(), d.cfg.detector_workers, d.service->max_batch());
  return {};
}

void Server::stop() noexcept {
  Impl& d = *impl_;
  if (!d.running.exchange(false)) return;
  asio::post(d.net, [&d] { d.close_all(); });
  for (auto& t : d.threads) t.join();
  d.threads.clear();
  // Every session is closed: the workers finish the frames they hold (their replies go nowhere)
  // and are joined, however long that takes, so no inference outlives the server's state.
  d.service->stop();
}

std::uint16_t Server::port() const noexcept { return impl_->bound_port.load(); }

void Server::set_default_task(proto::TaskMsg task) {
  if (Status st = check_label_limits(task.goal); !st) {
    spdlog::error("link: default task {} not set: {}", task.task_id, st.error().message);
    return;
  }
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

ServerStats Server::stats() const { return impl_->counters->snapshot(); }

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
