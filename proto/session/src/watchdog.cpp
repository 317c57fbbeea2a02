#include "grasp/session/watchdog.hpp"

#include <string>

namespace grasp::session {

Status validate(const HeartbeatConfig& cfg) {
  if (cfg.period_ms < 10 || cfg.period_ms > 60'000) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.heartbeat_period_ms: must be in [10, 60000], got " + std::to_string(cfg.period_ms));
  }
  if (cfg.miss_limit < 1 || cfg.miss_limit > 100) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link.heartbeat_miss_limit: must be in [1, 100], got " + std::to_string(cfg.miss_limit));
  }
  return {};
}

}  // namespace grasp::session
