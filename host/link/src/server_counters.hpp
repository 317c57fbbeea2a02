#pragma once
// The server's counters (private to grasp_host_link): ServerStats itself, kept as atomics.

#include <cstddef>
#include <cstdint>

#include <time.h>

#include "grasp/host_link/server.hpp"
#include "grasp/session/counters.hpp"

namespace grasp::host_link::detail {

struct Counters : session::CounterSet<ServerStats> {
  // A decode/auth/replay/parse error, counted in total and by its code.
  void error(ErrorCode code) noexcept {
    add(&ServerStats::protocol_errors);
    add(&ServerStats::errors_by_code, static_cast<std::size_t>(code));
  }
};

inline std::int64_t now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

}  // namespace grasp::host_link::detail
