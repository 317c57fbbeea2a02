#include "grasp/session/backoff.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace grasp::session {

Status validate(const BackoffConfig& cfg) {
  if (cfg.initial_ms < 1) {
    return make_error(ErrorCode::kInvalidArgument,
                      "backoff.initial_ms: must be >= 1, got " + std::to_string(cfg.initial_ms));
  }
  if (cfg.max_ms < cfg.initial_ms) {
    return make_error(ErrorCode::kInvalidArgument, "backoff.max_ms: must be >= initial_ms (" +
                                                       std::to_string(cfg.initial_ms) + "), got " +
                                                       std::to_string(cfg.max_ms));
  }
  if (!(cfg.multiplier >= 1.0) || !std::isfinite(cfg.multiplier)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "backoff.multiplier: must be >= 1, got " + std::to_string(cfg.multiplier));
  }
  if (!(cfg.jitter >= 0.0 && cfg.jitter <= 1.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "backoff.jitter: must be in [0, 1], got " + std::to_string(cfg.jitter));
  }
  return {};
}

std::int64_t Backoff::next_delay_ms(double u) noexcept {
  if (!(u >= 0.0)) u = 0.0;
  if (u >= 1.0) u = std::nextafter(1.0, 0.0);
  // Exponent capped so the power cannot overflow; max_ms caps the result anyway.
  const double exponent = std::min<double>(failures_, 62.0);
  const double base = std::min(static_cast<double>(cfg_.max_ms),
                               static_cast<double>(cfg_.initial_ms) * std::pow(cfg_.multiplier, exponent));
  if (failures_ < UINT32_MAX) ++failures_;
  const double jittered = base * (1.0 - cfg_.jitter * u);
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(jittered)));
}

}  // namespace grasp::session
