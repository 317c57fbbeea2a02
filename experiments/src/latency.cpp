#include "grasp/experiments/latency.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::experiments {

LatencyConfig paper_latency() {
  LatencyConfig c;
  c.name = "paper";
  // Inference: median 3.0 s, sigma 0.083 -> p95 = 3.0 * exp(1.645 * 0.083) = 3.44 s (paper).
  c.inference_ms = 3000.0;
  c.inference_sigma = 0.083;
  // Transport: two lognormal legs of median 234 ms (mean ~249 ms each) plus ~33 ms of
  // waiting for the next camera tick at 15 fps give a mean round trip of ~3.54 s (paper).
  c.uplink_ms = 234.0;
  c.downlink_ms = 234.0;
  c.transport_sigma = 0.35;
  c.measured_inference = false;
  c.camera_fps = 15.0;
  return c;
}

LatencyConfig lan_latency() {
  LatencyConfig c;
  c.name = "lan";
  c.uplink_ms = 1.0;
  c.downlink_ms = 0.5;
  c.transport_sigma = 0.2;
  c.measured_inference = true;
  c.inference_ms = 0.0;
  c.inference_sigma = 0.0;
  c.camera_fps = 30.0;
  return c;
}

LatencyConfig zero_latency() {
  LatencyConfig c;
  c.name = "zero";
  c.uplink_ms = 0.0;
  c.downlink_ms = 0.0;
  c.transport_sigma = 0.0;
  c.inference_ms = 0.0;
  c.inference_sigma = 0.0;
  c.measured_inference = false;
  c.camera_fps = 30.0;
  return c;
}

Result<LatencyConfig> latency_profile(std::string_view name) {
  if (name == "paper") return paper_latency();
  if (name == "lan") return lan_latency();
  if (name == "zero") return zero_latency();
  return make_error(ErrorCode::kInvalidArgument,
                    "latency profile: must be one of paper, lan, zero, got \"" + std::string(name) + "\"");
}

HostPipeline::HostPipeline(const LatencyConfig& cfg, std::uint64_t seed, std::int64_t start_us)
    : cfg_(cfg),
      rng_(seed ^ 0x6C6174656E6379ULL),
      start_us_(start_us),
      period_us_(
          std::max<std::int64_t>(1000, static_cast<std::int64_t>(std::llround(1e6 / std::max(0.1, cfg.camera_fps))))),
      host_free_us_(start_us),
      next_capture_us_(start_us),
      next_uplink_ms_(0.0) {
  next_uplink_ms_ = draw_lognormal(cfg_.uplink_ms, cfg_.transport_sigma);
}

double HostPipeline::draw_lognormal(double median, double sigma) {
  if (!(median > 0.0)) return 0.0;
  if (!(sigma > 0.0)) return median;
  return median * std::exp(sigma * rng_.normal());
}

std::int64_t HostPipeline::align_to_camera(std::int64_t t_us) const noexcept {
  if (t_us <= start_us_) return start_us_;
  const std::int64_t k = (t_us - start_us_ + period_us_ - 1) / period_us_;
  return start_us_ + k * period_us_;
}

Ticket HostPipeline::on_capture(std::int64_t now_us, double measured_inference_ms) {
  Ticket t;
  t.capture_us = now_us;
  t.uplink_ms = next_uplink_ms_;
  const auto arrival_us = now_us + static_cast<std::int64_t>(std::llround(t.uplink_ms * 1000.0));
  t.pick_us = std::max(arrival_us, host_free_us_);
  t.inference_ms = cfg_.measured_inference ? std::max(0.0, measured_inference_ms)
                                           : draw_lognormal(cfg_.inference_ms, cfg_.inference_sigma);
  host_free_us_ = t.pick_us + static_cast<std::int64_t>(std::llround(t.inference_ms * 1000.0));
  t.downlink_ms = draw_lognormal(cfg_.downlink_ms, cfg_.transport_sigma);
  t.reply_us = host_free_us_ + static_cast<std::int64_t>(std::llround(t.downlink_ms * 1000.0));

  // The host, once free, takes the newest frame that has reached it: the last camera tick t
  // with t + uplink <= host_free. Frames between are dropped, so we never render them.
  next_uplink_ms_ = draw_lognormal(cfg_.uplink_ms, cfg_.transport_sigma);
  const std::int64_t latest_useful = host_free_us_ - static_cast<std::int64_t>(std::llround(next_uplink_ms_ * 1000.0));
  std::int64_t next = start_us_;
  if (latest_useful > start_us_) next = start_us_ + ((latest_useful - start_us_) / period_us_) * period_us_;
  next_capture_us_ = std::max(next, align_to_camera(now_us + 1));
  return t;
}

}  // namespace grasp::experiments
