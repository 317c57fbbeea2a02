// Cost of one TaskController::step() with a new detection frame every tick (the
// worst case: selection + controller + slew + mixing each time), for 1, 8 and 32
// observations per frame. Baseline in the same run: copying the TickInput, which the
// loop has to do anyway to take the latest detections out of the single-slot box.
// Summary: ns per tick, ratio to the baseline, and the share of a 1 kHz tick (1000 µs).
#include <cstdio>
#include <map>
#include <string>

#include <benchmark/benchmark.h>

#include "grasp/control/config.hpp"
#include "grasp/control/task_controller.hpp"

namespace grasp::control {
namespace {

TickInput make_input(int n) {
  TickInput in;
  in.link_up = true;
  SplitMix64 r(5);
  for (int i = 0; i < n; ++i) {
    // Off-centre boxes: ALIGN never completes, so the controller runs every tick.
    in.detections.push(Observation{0, Box{0.8 + 0.1 * r.uniform(), 0.2 + 0.1 * r.uniform(), 0.05, 0.05}, r.uniform()});
  }
  return in;
}

void BM_Step(benchmark::State& state) {
  const ControlConfig cfg;
  TaskController ctl(cfg);
  TickInput in = make_input(static_cast<int>(state.range(0)));
  Task task;
  task.group_count = 1;
  std::int64_t now = 1'000'000;
  in.now_us = now;
  (void)ctl.start(task, now);
  for (auto _ : state) {
    now += 1'000;
    in.now_us = now;
    in.detections.capture_us = now - 500;
    TickOutput out = ctl.step(in);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["state_align"] = ctl.state() == TaskState::kAlign ? 1 : 0;
}

void BM_CopyInput(benchmark::State& state) {
  const TickInput src = make_input(32);
  TickInput dst;
  for (auto _ : state) {
    dst = src;
    benchmark::DoNotOptimize(dst);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

BENCHMARK(BM_Step)->ArgName("observations")->Arg(1)->Arg(8)->Arg(32);
BENCHMARK(BM_CopyInput);

class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      auto c = r.counters;
      rate_[r.benchmark_name()] = c["items_per_second"].value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    if (!rate_.count("BM_CopyInput")) return;
    const double base_ns = 1e9 / rate_["BM_CopyInput"];
    std::printf("\nsummary (ratio = step time / TickInput copy time, same run; budget = share of a 1 kHz tick)\n");
    std::printf("  %-26s %9.1f ns\n", "copy TickInput (baseline)", base_ns);
    for (const char* n : {"1", "8", "32"}) {
      const std::string key = std::string("BM_Step/observations:") + n;
      if (!rate_.count(key)) continue;
      const double ns = 1e9 / rate_[key];
      std::printf("  step, %2s observations      %9.1f ns   ratio %6.1fx   budget %7.4f %%\n", n, ns, ns / base_ns,
                  ns / 1e6 * 100.0);
    }
  }

 private:
  std::map<std::string, double> rate_;
};

}  // namespace
}  // namespace grasp::control

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  grasp::control::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
