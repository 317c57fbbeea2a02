// Embedded compiler latency per instruction over the unit-test instruction set.
// Reports p50/p99 of single compile_instruction() calls (goal: p99 < 1 ms) and, as a
// same-process baseline, serializing the resulting goal to JSON text (the Task payload),
// so the ratio compile/serialize is comparable across machines.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler_cases.hpp"
#include "grasp/planner/rule_compiler.hpp"

namespace {

using namespace grasp;
using Clock = std::chrono::steady_clock;

std::vector<std::string> instructions() {
  std::vector<std::string> out;
  out.reserve(std::size(planner::cases::kCases));
  for (const auto& c : planner::cases::kCases) out.emplace_back(c.instruction);
  return out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto idx = static_cast<std::size_t>(std::lround(p * static_cast<double>(v.size() - 1)));
  return v[std::min(idx, v.size() - 1)];
}

void report(benchmark::State& state, const std::vector<double>& us) {
  state.counters["p50_us"] = percentile(us, 0.50);
  state.counters["p99_us"] = percentile(us, 0.99);
  state.counters["max_us"] = percentile(us, 1.0);
  state.counters["instructions"] = static_cast<double>(instructions().size());
}

void BM_CompileInstruction(benchmark::State& state) {
  const auto texts = instructions();
  const WorkspaceLayout w = default_workspace();
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    auto g = planner::compile_instruction(texts[i], w);
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(g);
    if (!g.ok()) state.SkipWithError(g.error().message.c_str());
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    i = (i + 1) % texts.size();
  }
  report(state, us);
}
BENCHMARK(BM_CompileInstruction);

void BM_BaselineSerializeGoal(benchmark::State& state) {
  const auto texts = instructions();
  std::vector<GoalState> goals;
  goals.reserve(texts.size());
  for (const auto& t : texts) goals.push_back(*planner::compile_instruction(t, default_workspace()));
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::string s = to_json(goals[i]).dump();
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(s);
    if (us.size() < us.capacity()) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    i = (i + 1) % goals.size();
  }
  report(state, us);
}
BENCHMARK(BM_BaselineSerializeGoal);

}  // namespace

BENCHMARK_MAIN();
