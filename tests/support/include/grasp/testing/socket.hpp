#pragma once
// Blocking loopback sockets for tests and benches: 127.0.0.1 only, TCP_NODELAY on every
// connected socket. Every call that can wait takes a timeout, except the full-buffer read and
// write, which return as soon as the peer closes.
#include <cstddef>
#include <cstdint>
#include <utility>

namespace grasp::testing {

// A socket listening on 127.0.0.1:port (0: an ephemeral port), or -1.
int listen_loopback(std::uint16_t port = 0, int backlog = 4);
// The port a bound socket listens on (0 on error).
std::uint16_t local_port(int fd);
// A socket connected to 127.0.0.1:port with TCP_NODELAY, or -1.
int connect_loopback(std::uint16_t port);
// The next connection on `listen_fd` within the timeout (TCP_NODELAY set), or -1.
int accept_within(int listen_fd, int timeout_ms);
// A connected pair {client fd, accepted fd}, both TCP_NODELAY; {-1, -1} on error.
std::pair<int, int> loopback_pair();

// All n bytes, or false when the peer closes (or on error). MSG_NOSIGNAL: no SIGPIPE.
bool write_all(int fd, const std::uint8_t* data, std::size_t n);
bool read_exact(int fd, std::uint8_t* data, std::size_t n);

}  // namespace grasp::testing
