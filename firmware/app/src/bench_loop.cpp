#include "grasp/app/bench_loop.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "grasp/app/rt_loop.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/image/file.hpp"

namespace grasp::app {

LatencySummary summarize(const LatencyHistogram& h) {
  LatencySummary s;
  s.samples = h.count();
  s.min_us = h.min_us();
  s.avg_us = h.mean_us();
  s.p50_us = h.percentile_us(0.50);
  s.p99_us = h.percentile_us(0.99);
  s.p999_us = h.percentile_us(0.999);
  s.max_us = h.max_us();
  s.overflows = h.overflows();
  return s;
}

LatencySummary CyclictestResult::summary() const {
  LatencySummary s;
  for (const auto c : buckets) s.samples += c;
  s.samples += overflows;
  s.min_us = min_us;
  s.avg_us = avg_us;
  s.p50_us = std::min(percentile_of(buckets, overflows, max_us, 0.50), max_us);
  s.p99_us = std::min(percentile_of(buckets, overflows, max_us, 0.99), max_us);
  s.p999_us = std::min(percentile_of(buckets, overflows, max_us, 0.999), max_us);
  s.max_us = max_us;
  s.overflows = overflows;
  return s;
}

Result<CyclictestResult> parse_cyclictest_histogram(std::string_view text) {
  CyclictestResult r;
  bool in_hist = false, saw_max = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string line(text.substr(pos, end - pos));
    pos = end + 1;
    if (line.rfind("# Histogram Overflows:", 0) == 0) {
      r.overflows = std::strtoull(line.c_str() + 22, nullptr, 10);
    } else if (line.rfind("# Histogram", 0) == 0) {
      in_hist = true;
    } else if (line.rfind("# Min Latencies:", 0) == 0) {
      r.min_us = std::strtoll(line.c_str() + 16, nullptr, 10);
    } else if (line.rfind("# Avg Latencies:", 0) == 0) {
      r.avg_us = std::strtod(line.c_str() + 16, nullptr);
    } else if (line.rfind("# Max Latencies:", 0) == 0) {
      r.max_us = std::strtoll(line.c_str() + 16, nullptr, 10);
      saw_max = true;
    } else if (in_hist && !line.empty() && line[0] != '#') {
      char* after = nullptr;
      const unsigned long long bucket = std::strtoull(line.c_str(), &after, 10);
      if (after == line.c_str()) continue;
      const unsigned long long count = std::strtoull(after, nullptr, 10);
      if (bucket > 10'000'000)
        return make_error(ErrorCode::kInvalidArgument, "cyclictest: bucket out of range: " + line);
      if (r.buckets.size() <= bucket) r.buckets.resize(bucket + 1, 0);
      r.buckets[bucket] = count;
    }
  }
  if (!in_hist || !saw_max) {
    return make_error(ErrorCode::kInvalidArgument, "cyclictest: no histogram in its output (was it run with -h N -q?)");
  }
  return r;
}

namespace {

class EmptyTick final : public TickTask {
 public:
  explicit EmptyTick(hal::Clock& c) : clock_(c) {}
  void read(const TickInfo&) noexcept override { sink_ += clock_.now_us(); }
  void update(const TickInfo&) noexcept override {}
  void write(const TickInfo&) noexcept override {}
  std::int64_t sink_ = 0;

 private:
  hal::Clock& clock_;
};

// Runs a command and captures stdout; 2>&1 so cyclictest's complaints land in the error text.
Result<std::string> run_capture(const std::string& cmd) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return make_error(ErrorCode::kIo, "cannot run " + cmd);
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = ::pclose(p);
  if (rc != 0) {
    return make_error(ErrorCode::kIo, "'" + cmd + "' exited with status " + std::to_string(WEXITSTATUS(rc)) + ": " +
                                          out.substr(0, 300));
  }
  return out;
}

// CPU + memory load: each thread streams through 32 MiB (cache and TLB pressure) and spins.
void load_worker(const std::atomic<bool>& stop) {
  std::vector<std::uint8_t> buf(32u << 20);
  std::uint64_t x = 1;
  while (!stop.load(std::memory_order_relaxed)) {
    for (std::size_t i = 0; i < buf.size(); i += 64) {
      buf[i] = static_cast<std::uint8_t>(x);
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    }
  }
}

std::string fmt_row(const char* name, double a, std::optional<double> b) {
  if (!b) return fmt::format("  {:<8} {:>10.1f} {:>12}\n", name, a, "-");
  const std::string ratio = *b > 0 ? fmt::format("{:.2f}x", a / *b) : "-";
  return fmt::format("  {:<8} {:>10.1f} {:>12.1f} {:>8}\n", name, a, *b, ratio);
}

}  // namespace

std::string BenchLoopReport::text(const BenchLoopOptions& o) const {
  std::string s;
  s += fmt::format("bench-loop: {:.0f} Hz for {:.0f} s, priority {}, load {}, cyclictest {}, {}\n", o.rate_hz,
                   o.seconds, o.priority, o.load ? "on" : "off", o.sequential ? "after" : "concurrent", realtime);
  s += fmt::format("  wake-up latency (us)  grasp-fw   cyclictest    ratio\n");
  const auto c = cyclictest;
  auto opt = [&](auto f) -> std::optional<double> { return c ? std::optional<double>(f(*c)) : std::nullopt; };
  s += fmt_row("min", static_cast<double>(loop.min_us), opt([](auto& x) { return static_cast<double>(x.min_us); }));
  s += fmt_row("avg", loop.avg_us, opt([](auto& x) { return x.avg_us; }));
  s += fmt_row("p50", static_cast<double>(loop.p50_us), opt([](auto& x) { return static_cast<double>(x.p50_us); }));
  s += fmt_row("p99", static_cast<double>(loop.p99_us), opt([](auto& x) { return static_cast<double>(x.p99_us); }));
  s += fmt_row("p99.9", static_cast<double>(loop.p999_us), opt([](auto& x) { return static_cast<double>(x.p999_us); }));
  s += fmt_row("max", static_cast<double>(loop.max_us), opt([](auto& x) { return static_cast<double>(x.max_us); }));
  s += fmt::format("  samples {:>10} {:>12}\n", loop.samples, c ? std::to_string(c->samples) : "-");
  s += fmt::format("  overruns {} (missed periods {}), compute p99 {} us, max {} us\n", overruns, missed_periods,
                   compute.p99_us, compute.max_us);
  if (!c) s += "  cyclictest: " + cyclictest_error + "\n";
  // Text histogram: 12 log-spaced bins up to the larger max.
  const std::int64_t top = std::max<std::int64_t>(loop.max_us, c ? c->max_us : 0);
  s += "  histogram (us bin: grasp-fw | cyclictest)\n";
  std::int64_t lo = 0;
  for (std::int64_t hi = 8; lo <= top && lo < static_cast<std::int64_t>(loop_buckets.size()); hi *= 2) {
    auto sum = [&](const std::vector<std::uint64_t>& b) {
      std::uint64_t t = 0;
      for (std::int64_t i = lo; i < hi && i < static_cast<std::int64_t>(b.size()); ++i)
        t += b[static_cast<std::size_t>(i)];
      return t;
    };
    s += fmt::format("  [{:>5}, {:>5}) {:>9} | {}\n", lo, hi, sum(loop_buckets),
                     c ? std::to_string(sum(cyclictest_buckets)) : "-");
    lo = hi;
  }
  s += fmt::format("  beyond range: {} | {}\n", loop.overflows, c ? std::to_string(c->overflows) : "-");
  return s;
}

Result<BenchLoopReport> run_bench_loop(const BenchLoopOptions& o) {
  LoopConfig cfg;
  cfg.rate_hz = o.rate_hz;
  cfg.rt_priority = o.priority;
  cfg.histogram_max_us = o.histogram_max_us;
  if (Status s = validate(cfg); !s) return s.error();
  if (!(o.seconds >= 1 && o.seconds <= 3600))
    return make_error(ErrorCode::kInvalidArgument, "bench-loop: --seconds must be in [1, 3600]");

  std::atomic<bool> stop_load{false};
  std::vector<std::thread> load;
  if (o.load) {
    const unsigned n = std::max(1u, std::thread::hardware_concurrency());
    for (unsigned i = 0; i < n; ++i) load.emplace_back(load_worker, std::cref(stop_load));
  }

  const std::int64_t interval_us = period_us(cfg);
  Result<std::string> cyclic_out = make_error(ErrorCode::kNotFound, "not run (--no-cyclictest)");
  std::thread cyclic;
  std::string cyclic_cmd;
  if (o.run_cyclictest) {
    if (::access(o.cyclictest.c_str(), X_OK) != 0) {
      cyclic_out = make_error(ErrorCode::kNotFound, o.cyclictest + " not found (apt-get install rt-tests)");
    } else {
      const std::string cmd = fmt::format("{} -m -p {} -i {} -D {}s -h {} -q", o.cyclictest, o.priority, interval_us,
                                          static_cast<long>(std::lround(o.seconds)), o.histogram_max_us);
      if (!o.sequential) cyclic = std::thread([&cyclic_out, cmd] { cyclic_out = run_capture(cmd); });
      cyclic_cmd = cmd;
    }
  }

  hal::SteadyClock clock;
  RtLoop loop(clock, cfg);
  BenchLoopReport report;
  std::thread rt([&] {
    report.realtime = make_thread_realtime(cfg).summary();
    EmptyTick tick(clock);
    std::atomic<bool> never{false};
    loop.run(tick, never, static_cast<std::uint64_t>(std::llround(o.seconds * o.rate_hz)));
  });
  rt.join();
  if (o.sequential && !cyclic_cmd.empty()) cyclic_out = run_capture(cyclic_cmd);
  if (cyclic.joinable()) cyclic.join();
  stop_load.store(true);
  for (auto& t : load) t.join();

  report.loop = summarize(loop.stats().wake_latency_us);
  report.compute = summarize(loop.stats().compute_us);
  report.overruns = loop.stats().overruns;
  report.missed_periods = loop.stats().missed_periods;
  report.loop_buckets = loop.stats().wake_latency_us.buckets();
  if (cyclic_out) {
    auto parsed = parse_cyclictest_histogram(*cyclic_out);
    if (parsed) {
      report.cyclictest = parsed->summary();
      report.cyclictest_buckets = parsed->buckets;
    } else {
      report.cyclictest_error = parsed.error().message;
    }
  } else {
    report.cyclictest_error = cyclic_out.error().message;
  }
  if (o.png) {
    const std::int64_t top =
        std::max<std::int64_t>(report.loop.p999_us, report.cyclictest ? report.cyclictest->p999_us : 0);
    if (Status s = write_histogram_png(*o.png, report.loop_buckets, report.cyclictest_buckets,
                                       std::clamp<std::int64_t>(top * 3 / 2, 50, o.histogram_max_us));
        !s) {
      return s.error();
    }
  }
  return report;
}

namespace {

// The 1 us histogram h summed into `bars` bins of bin_us each (the last one takes the overflow).
std::vector<std::uint64_t> binned_histogram(const std::vector<std::uint64_t>& h, double bin_us, int bars) {
  std::vector<std::uint64_t> out(static_cast<std::size_t>(bars), 0);
  for (std::size_t i = 0; i < h.size(); ++i) {
    const auto k = std::min<std::size_t>(static_cast<std::size_t>(bars) - 1,
                                         static_cast<std::size_t>(static_cast<double>(i) / bin_us));
    out[k] += h[i];
  }
  return out;
}

}  // namespace

Status write_histogram_png(const std::filesystem::path& file, const std::vector<std::uint64_t>& a,
                           const std::vector<std::uint64_t>& b, std::int64_t x_max_us) {
  constexpr int kW = 900, kH = 420, kLeft = 50, kRight = 20, kTop = 20, kBottom = 40;
  constexpr int kBars = 100;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(kW) * kH * 3, 255);
  auto put = [&](int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t bl) {
    if (x < 0 || y < 0 || x >= kW || y >= kH) return;
    std::uint8_t* p = &px[(static_cast<std::size_t>(y) * kW + x) * 3];
    p[0] = r;
    p[1] = g;
    p[2] = bl;
  };
  const double bin_us = std::max(1.0, static_cast<double>(x_max_us) / kBars);
  const auto ba = binned_histogram(a, bin_us, kBars), bb = binned_histogram(b, bin_us, kBars);
  std::uint64_t peak = 1;
  for (int i = 0; i < kBars; ++i)
    peak = std::max({peak, ba[static_cast<std::size_t>(i)], bb[static_cast<std::size_t>(i)]});
  const double log_peak = std::log10(static_cast<double>(peak) + 1.0);
  const int plot_w = kW - kLeft - kRight, plot_h = kH - kTop - kBottom;
  const int slot = plot_w / kBars;
  auto bar = [&](int i, std::uint64_t count, int offset, std::uint8_t r, std::uint8_t g, std::uint8_t bl) {
    if (count == 0) return;
    const int h = static_cast<int>(plot_h * std::log10(static_cast<double>(count) + 1.0) / log_peak);
    const int x0 = kLeft + i * slot + offset;
    for (int x = x0; x < x0 + std::max(1, slot / 2 - 1); ++x) {
      for (int y = kTop + plot_h - h; y < kTop + plot_h; ++y) put(x, y, r, g, bl);
    }
  };
  for (int i = 0; i < kBars; ++i) {
    bar(i, ba[static_cast<std::size_t>(i)], 0, 31, 119, 180);
    bar(i, bb[static_cast<std::size_t>(i)], slot / 2, 255, 127, 14);
  }
  // Axes, with a tick every 10 bars (x) and every decade (y).
  for (int x = kLeft; x < kW - kRight; ++x) put(x, kTop + plot_h, 0, 0, 0);
  for (int y = kTop; y <= kTop + plot_h; ++y) put(kLeft - 1, y, 0, 0, 0);
  for (int i = 0; i <= kBars; i += 10) {
    for (int y = 0; y < 6; ++y) put(kLeft + i * slot, kTop + plot_h + y, 0, 0, 0);
  }
  for (double d = 1; d <= peak; d *= 10) {
    const int y = kTop + plot_h - static_cast<int>(plot_h * std::log10(d + 1.0) / log_peak);
    for (int x = kLeft - 6; x < kLeft; ++x) put(x, y, 0, 0, 0);
  }
  return image::write_png_file(file, image::ImageView::packed(image::PixelLayout::kRgb8, px.data(), kW, kH));
}

}  // namespace grasp::app
