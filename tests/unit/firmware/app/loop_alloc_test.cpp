// The loop body must not allocate. This binary replaces global operator new/delete with
// counting versions and checks the count does not move across thousands of ticks after warm-up.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "fake_servo.hpp"
#include "grasp/app/control_tick.hpp"
#include "grasp/app/rt_loop.hpp"
#include "grasp/control/config.hpp"
#include "grasp/hal/clock.hpp"

namespace {
std::atomic<std::uint64_t> g_allocs{0};
}
void* operator new(std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace grasp::app;
namespace control = grasp::control;

TEST(LoopAllocations, EmptyTickLoopAllocatesNothing) {
  grasp::hal::ManualClock clock;
  RtLoop loop(clock, {.rate_hz = 1000});
  class Nop final : public TickTask {
    void read(const TickInfo&) noexcept override {}
    void update(const TickInfo&) noexcept override {}
    void write(const TickInfo&) noexcept override {}
  } task;
  std::atomic<bool> stop{false};
  loop.run(task, stop, 10);
  const auto before = g_allocs.load();
  loop.run(task, stop, 10'000);
  EXPECT_EQ(g_allocs.load() - before, 0u);
  EXPECT_EQ(loop.stats().ticks, 10'010u);
}

TEST(LoopAllocations, ControlTickThroughTheWholeTaskAllocatesNothing) {
  control::ControlConfig cfg;
  control::TaskController ctl(cfg);
  grasp::app::testing::FakeServo servo(ctl.arm().actuator_count());
  ControlIo io;
  auto tick = ControlTick::create(ctl, servo, io);
  ASSERT_TRUE(tick.ok());

  grasp::hal::ManualClock clock;
  RtLoop loop(clock, {.rate_hz = 50});
  // The link thread's side, run here between ticks: new detections every 5th tick drift the
  // target toward the centre and grow it, so the FSM walks SEARCH -> ALIGN -> APPROACH -> GRASP.
  std::uint64_t n = 0;
  clock.set_on_sleep([&](std::int64_t, std::int64_t to_us) {
    ++n;
    if (n % 5 == 0 && n < 2000) {
      control::DetectionFrame& f = io.detections.back();
      f.clear();
      f.capture_us = to_us - 1000;
      const double k = std::min(1.0, static_cast<double>(n) / 1500.0);
      f.push({0, grasp::Box{0.5 + 0.2 * (1 - k), 0.5, 0.1 + 0.4 * k, 0.1 + 0.4 * k}, 0.8});
      io.detections.publish();
    }
    if (n == 3) {
      TaskCommand& c = io.commands.back();
      c.seq = 1;
      c.kind = TaskCommand::Kind::kStart;
      c.task.group_count = 1;
      io.commands.publish();
    }
  });
  io.link_up.store(true);
  std::atomic<bool> stop{false};
  loop.run(**tick, stop, 20);  // warm-up
  const auto before = g_allocs.load();
  std::uint32_t states_seen = 0;
  for (int chunk = 0; chunk < 30; ++chunk) {
    loop.run(**tick, stop, 100);
    states_seen |= 1u << static_cast<unsigned>((*tick)->last_output().state);
  }
  const auto allocs = g_allocs.load() - before;
  EXPECT_EQ(allocs, 0u);
  EXPECT_GT(servo.writes, 3000u);
  // It really ran the task: more than one state was visited.
  EXPECT_GT(__builtin_popcount(states_seen), 1);
}
