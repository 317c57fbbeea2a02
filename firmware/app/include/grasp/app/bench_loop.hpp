#pragma once
// `grasp-fw bench-loop`: runs the firmware's own RtLoop (SteadyClock, SCHED_FIFO when
// permitted) with an empty tick, and in the same run, concurrently, Debian's cyclictest at the
// same interval and priority (concurrently by default, so both see the same machine noise;
// --sequential runs cyclictest right after the loop instead). Reports wake-up latency
// percentiles side by side, as text and as a PNG histogram.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/app/histogram.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

struct LatencySummary {
  std::uint64_t samples = 0;
  std::int64_t min_us = 0;
  double avg_us = 0.0;
  std::int64_t p50_us = 0;
  std::int64_t p99_us = 0;
  std::int64_t p999_us = 0;
  std::int64_t max_us = 0;
  std::uint64_t overflows = 0;  // samples beyond the histogram range
};
LatencySummary summarize(const LatencyHistogram& h);

// cyclictest -q -h N output: "# Histogram" then "NNNNNN CCCCCC" per µs bucket (first thread
// column), then "# Total/Min/Avg/Max Latencies/Histogram Overflows" lines.
struct CyclictestResult {
  std::vector<std::uint64_t> buckets;
  std::uint64_t overflows = 0;
  std::int64_t min_us = 0;
  double avg_us = 0.0;
  std::int64_t max_us = 0;
  [[nodiscard]] LatencySummary summary() const;
};
Result<CyclictestResult> parse_cyclictest_histogram(std::string_view text);

struct BenchLoopOptions {
  double rate_hz = 50.0;
  double seconds = 10.0;
  int priority = 80;
  bool load = false;
  bool run_cyclictest = true;
  // false: cyclictest runs concurrently with the loop (same noise, but they interact: cyclictest
  // sets /dev/cpu_dma_latency to 0 for its lifetime). true: cyclictest runs right after the loop.
  bool sequential = false;
  std::string cyclictest = "/usr/bin/cyclictest";
  std::int64_t histogram_max_us = 10'000;
  std::optional<std::filesystem::path> png;
};

struct BenchLoopReport {
  LatencySummary loop;
  LatencySummary compute;
  std::uint64_t overruns = 0;
  std::uint64_t missed_periods = 0;
  std::string realtime;  // RealtimeReport::summary()
  std::optional<LatencySummary> cyclictest;
  std::string cyclictest_error;  // why there is no cyclictest figure
  std::vector<std::uint64_t> loop_buckets;
  std::vector<std::uint64_t> cyclictest_buckets;
  [[nodiscard]] std::string text(const BenchLoopOptions& o) const;
};

Result<BenchLoopReport> run_bench_loop(const BenchLoopOptions& options);

// Histogram bars (log count axis) of up to two series: blue = grasp-fw, orange = cyclictest.
Status write_histogram_png(const std::filesystem::path& file, const std::vector<std::uint64_t>& a,
                           const std::vector<std::uint64_t>& b, std::int64_t x_max_us);

}  // namespace grasp::app
