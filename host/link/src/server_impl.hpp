#pragma once
// Server::Impl (private to grasp_host_link): the server's lifetime, its accept loop, the
// registry of sessions and the detector service.
//
//   server.cpp             the public API, the accept loop, start/stop
//   session.cpp            one connection: reading, the handshake's flow, heartbeats, messages
//   session_handshake.cpp  the Hello's key check, the namesake rule, the session cap, admission
//   session_tx.cpp         one connection's writes (the network strand's queue, a worker's direct send)
//   detector_service.cpp   the inference pool every robot session shares

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/asio.hpp>

#include "detector_service.hpp"
#include "grasp/host_link/server.hpp"
#include "grasp/session/admission.hpp"
#include "server_counters.hpp"

namespace grasp::host_link {

struct Server::Impl {
  explicit Impl(ServerConfig c) : cfg(std::move(c)), io(static_cast<int>(cfg.io_threads)) {}
  ~Impl() {
    // Before any session state goes: no inference may still run when it does.
    if (service) service->stop();
  }
  ServerConfig cfg;
  // io_threads threads run `io`. All network state (sessions, sockets, timers, the maps below)
  // lives on one strand, `net`, so it is touched by one thread at a time exactly as with a single
  // network thread; inference runs on the service's own threads.
  boost::asio::io_context io;
  boost::asio::strand<boost::asio::io_context::executor_type> net{boost::asio::make_strand(io)};
  std::optional<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> guard;
  boost::asio::ip::tcp::acceptor acceptor{net};  // accepted sockets (and so all their handlers) use the strand
  std::vector<std::thread> threads;
  std::shared_ptr<detail::Counters> counters = std::make_shared<detail::Counters>();
  std::unique_ptr<detail::DetectorService> service;  // made in Server::create
  std::shared_ptr<ServerObserver> observer;          // set before start(), read-only afterwards
  std::atomic<std::uint16_t> bound_port{0};
  std::atomic<bool> running{false};

  // Network-strand state.
  session::Admission admission{session::AdmissionConfig{cfg.max_pending, cfg.max_pending_per_address}};
  std::size_t authenticated = 0;  // sessions past a verified Hello (<= cfg.max_sessions)
  std::uint64_t next_id = 1;
  std::map<std::uint64_t, std::weak_ptr<Session>> connections;
  std::map<std::string, std::weak_ptr<Session>> robots;
  std::optional<proto::TaskMsg> default_task;
  std::map<std::string, proto::TaskMsg> robot_tasks;

  void accept();
  Status deliver_task(const std::string& robot, const proto::TaskMsg& task);
  void close_all();
};

namespace detail {
// "address:port" of a connected socket, "?" when unknown.
std::string describe(const boost::asio::ip::tcp::socket& s);
// The peer's address without the port (admission counts per address), "?" when unknown.
std::string address_of(const boost::asio::ip::tcp::socket& s);
}  // namespace detail

}  // namespace grasp::host_link
