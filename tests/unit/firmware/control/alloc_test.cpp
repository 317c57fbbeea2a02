// The per-tick API is documented RT-safe: prove step(), start() and the selector do not
// touch the heap, by counting global operator new calls around them.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/control/config.hpp"
#include "grasp/control/task_controller.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// GCC inlines these replacements into callers and then mistakes the malloc/free pairing
// for a new/free mismatch; the pairing is correct by construction here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace grasp::control {
namespace {

TEST(ControlRtSafety, CounterSeesHeapAllocations) {
  // Positive control: config parsing (start-up code) does allocate, and is counted.
  const long before = g_allocations.load();
  const auto cfg = parse_control_config(nlohmann::json::parse(R"({"controller": {"alpha": 0.25}})"));
  ASSERT_TRUE(cfg.ok());
  EXPECT_GT(g_allocations.load() - before, 0);
}

TEST(ControlRtSafety, StepStartAndSelectionDoNotAllocate) {
  ControlConfig cfg;
  cfg.fsm.grasp_us = 0;
  cfg.fsm.release_us = 0;
  cfg.fsm.settle_us = 0;
  TaskController ctl(cfg);  // construction may allocate (config strings): start-up only
  Task task;
  task.group_count = 2;
  task.groups[0].place_target = GantryTarget{0.1, 0.1, 0.1};
  task.groups[1].place_target = GantryTarget{0.5, 0.3, 0.1};
  TickInput in;
  in.link_up = true;
  SplitMix64 r(99);
  std::int64_t now = 0;
  long during = 0;
  int states_seen = 0;
  TaskState last = TaskState::kIdle;
  for (int t = 0; t < 20000; ++t) {
    now += 20'000;
    in.now_us = now;
    in.detections.clear();
    in.detections.capture_us = now - 5'000;
    const double size = r.uniform() < 0.2 ? 0.6 : 0.1;
    in.detections.push(Observation{static_cast<std::uint8_t>(r.below(2)),
                                   Box{0.3 + 0.4 * r.uniform(), 0.3 + 0.4 * r.uniform(), size, size}, r.uniform()});
    in.link_up = r.below(50) != 0;
    const long before = g_allocations.load();
    if (ctl.state() == TaskState::kIdle || ctl.state() == TaskState::kDone) (void)ctl.start(task, now);
    const TickOutput out = ctl.step(in);
    during += g_allocations.load() - before;
    if (out.state != last) ++states_seen;
    last = out.state;
  }
  EXPECT_EQ(during, 0);
  EXPECT_GT(states_seen, 10);  // the loop went through the machine, not one state
}

}  // namespace
}  // namespace grasp::control
