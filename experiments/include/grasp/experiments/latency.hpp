#pragma once
// Emulated network + inference latency for the in-process runner, in simulated time.
//
// The real system streams frames from the Pi and the host works on the newest frame it has
// (DESIGN.md, "Host, per frame"). HostPipeline is a discrete-event model of exactly that, so
// an in-process episode sees detections as late, and as sparse, as the paper's WiFi + laptop
// GroundingDINO setup delivered them:
//   - the Pi captures a frame every camera period; each frame takes `uplink` to reach the host;
//   - the host, when idle, takes the newest frame that has arrived and spends `inference` on it;
//   - the reply takes `downlink` to come back.
// Frames the host never takes are dropped (latest wins), so the runner renders and detects only
// the frames the host will actually process: when inference starts, the next frame the host
// will pick is the one captured at (host free time - uplink), which is in the future. That keeps
// the cost per detection at one render + one real detector call.
//
// Paper reading (Table II): "Network(s)" is the mean round trip for the Pi to transmit a frame
// and receive the annotated frame -- so it INCLUDES inference; "Inference(s)" is the 95th
// percentile of inference calls. The paper's full system: 3.54 s and 3.44 s. paper_latency()
// reproduces those: inference lognormal with median 3.0 s and p95 ~3.44 s, transport ~0.1 s.
//
// Pure logic, deterministic from the seed.

#include <cstdint>
#include <string>
#include <string_view>

#include "grasp/proto/result.hpp"
#include "grasp/sim/rng.hpp"

namespace grasp::experiments {

struct LatencyConfig {
  std::string name = "paper";
  double uplink_ms = 50.0;         // one-way Pi -> host, median of a lognormal
  double downlink_ms = 50.0;       // one-way host -> Pi, median
  double transport_sigma = 0.35;   // lognormal shape of both transport legs
  double inference_ms = 3000.0;    // median inference time
  double inference_sigma = 0.083;  // lognormal shape; p95 = median * exp(1.645 sigma)
  // Use the measured wall time of the real detector call as the inference delay instead
  // (the "lan" profile: what this machine actually does).
  bool measured_inference = false;
  double camera_fps = 15.0;  // Pi capture rate
};

// Paper Table II, full system: round trip 3.54 s (incl. inference), inference p95 3.44 s.
LatencyConfig paper_latency();
// Loopback / wired LAN with the embedded detector: ~1 ms transport, measured inference.
LatencyConfig lan_latency();
// No latency at all (idealized; for tests of the control path).
LatencyConfig zero_latency();
Result<LatencyConfig> latency_profile(std::string_view name);  // "paper" | "lan" | "zero"

// One frame the host will process.
struct Ticket {
  std::int64_t capture_us = 0;  // when the frame was exposed (sim clock)
  std::int64_t pick_us = 0;     // when the host started inference on it
  std::int64_t reply_us = 0;    // when the detections reach the Pi
  double uplink_ms = 0.0;
  double downlink_ms = 0.0;
  double inference_ms = 0.0;  // emulated (or measured) inference time
  [[nodiscard]] double round_trip_ms() const noexcept { return static_cast<double>(reply_us - capture_us) / 1000.0; }
};

class HostPipeline {
 public:
  HostPipeline(const LatencyConfig& cfg, std::uint64_t seed, std::int64_t start_us = 0);

  // True when the frame the host will process next is captured at or before now_us.
  [[nodiscard]] bool capture_due(std::int64_t now_us) const noexcept { return now_us >= next_capture_us_; }
  [[nodiscard]] std::int64_t next_capture_us() const noexcept { return next_capture_us_; }

  // The caller captured (rendered) the due frame at now_us and, if measured_inference,
  // measured the detector's wall time. Returns the frame's timing; schedules the next capture.
  Ticket on_capture(std::int64_t now_us, double measured_inference_ms = 0.0);

  [[nodiscard]] const LatencyConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] std::int64_t camera_period_us() const noexcept { return period_us_; }

 private:
  double draw_lognormal(double median, double sigma);
  std::int64_t align_to_camera(std::int64_t t_us) const noexcept;  // first camera tick >= t_us

  LatencyConfig cfg_;
  sim::Rng rng_;
  std::int64_t start_us_;
  std::int64_t period_us_;
  std::int64_t host_free_us_;
  std::int64_t next_capture_us_;
  double next_uplink_ms_;
};

}  // namespace grasp::experiments
