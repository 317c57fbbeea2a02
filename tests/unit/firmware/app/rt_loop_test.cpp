#include <gtest/gtest.h>

#include <map>
#include <string>
#include <thread>
#include <vector>

#include "grasp/app/rt_loop.hpp"
#include "grasp/hal/clock.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::app;
using grasp::hal::LockstepClock;
using grasp::hal::ManualClock;

namespace {

// Records each phase call; optionally burns simulated compute time on the test clock.
class Recorder final : public TickTask {
 public:
  explicit Recorder(ManualClock* clock = nullptr) : clock_(clock) {}
  void read(const TickInfo& i) noexcept override {
    calls.push_back('r');
    infos.push_back(i);
  }
  void update(const TickInfo& i) noexcept override {
    calls.push_back('u');
    if (clock_ && compute_us_at.count(i.tick)) clock_->advance_us(compute_us_at.at(i.tick));
  }
  void write(const TickInfo&) noexcept override { calls.push_back('w'); }
  std::string calls;
  std::vector<TickInfo> infos;
  std::map<std::uint64_t, std::int64_t> compute_us_at;

 private:
  ManualClock* clock_;
};

}  // namespace

TEST(RtLoop, DeadlinesAreAbsoluteAndExactlyOnePeriodApart) {
  ManualClock clock(1'000);
  RtLoop loop(clock, {.rate_hz = 50});
  Recorder task;
  std::atomic<bool> stop{false};
  loop.run(task, stop, 100);
  ASSERT_EQ(task.infos.size(), 100u);
  for (std::size_t i = 0; i < task.infos.size(); ++i) {
    EXPECT_EQ(task.infos[i].deadline_us, 1'000 + static_cast<std::int64_t>(i + 1) * 20'000);
    EXPECT_EQ(task.infos[i].tick, i);
  }
  EXPECT_EQ(loop.stats().ticks, 100u);
  EXPECT_EQ(loop.stats().overruns, 0u);
}

TEST(RtLoop, EachTickRunsReadThenUpdateThenWrite) {
  ManualClock clock;
  RtLoop loop(clock, {.rate_hz = 1000});
  Recorder task;
  std::atomic<bool> stop{false};
  loop.run(task, stop, 3);
  EXPECT_EQ(task.calls, "ruwruwruw");
}

TEST(RtLoop, WakeUpLatencyIsRecordedPerTick) {
  ManualClock clock;
  clock.set_sleep_overshoot_us(37);
  RtLoop loop(clock, {.rate_hz = 250});
  Recorder task;
  std::atomic<bool> stop{false};
  loop.run(task, stop, 50);
  const auto& h = loop.stats().wake_latency_us;
  EXPECT_EQ(h.count(), 50u);
  EXPECT_EQ(h.min_us(), 37);
  EXPECT_EQ(h.max_us(), 37);
  EXPECT_EQ(task.infos[0].wake_us - task.infos[0].deadline_us, 37);
}

TEST(RtLoop, OverrunSkipsMissedPeriodsAndStaysOnTheGrid) {
  ManualClock clock(0);
  RtLoop loop(clock, {.rate_hz = 50});
  Recorder task(&clock);
  task.compute_us_at[4] = 45'000;  // tick 4 takes 2.25 periods
  std::atomic<bool> stop{false};
  loop.run(task, stop, 8);
  EXPECT_EQ(loop.stats().overruns, 1u);
  EXPECT_EQ(loop.stats().missed_periods, 2u);
  EXPECT_EQ(loop.stats().compute_us.max_us(), 45'000);
  // Tick 4 was due at 100 ms and ended at 145 ms: 120 and 140 ms are skipped, tick 5 is at 160 ms.
  EXPECT_EQ(task.infos[4].deadline_us, 100'000);
  EXPECT_EQ(task.infos[5].deadline_us, 160'000);
  for (const auto& i : task.infos) EXPECT_EQ(i.deadline_us % 20'000, 0);
  EXPECT_EQ(loop.live_overruns(), 1u);
}

TEST(RtLoop, StopFlagEndsTheLoopAtTheNextTick) {
  ManualClock clock;
  RtLoop loop(clock, {.rate_hz = 100});
  std::atomic<bool> stop{false};
  class Stopper final : public TickTask {
   public:
    explicit Stopper(std::atomic<bool>& s) : s_(s) {}
    void read(const TickInfo& i) noexcept override {
      if (i.tick == 9) s_.store(true);
    }
    void update(const TickInfo&) noexcept override {}
    void write(const TickInfo&) noexcept override {}

   private:
    std::atomic<bool>& s_;
  } task(stop);
  loop.run(task, stop);
  EXPECT_EQ(loop.stats().ticks, 10u);
}

TEST(RtLoop, RunsInLockstepWithASimulatorFasterThanRealTime) {
  LockstepClock clock(0);
  RtLoop loop(clock, {.rate_hz = 1000});
  class Count final : public TickTask {
   public:
    void read(const TickInfo&) noexcept override { ++n; }
    void update(const TickInfo&) noexcept override {}
    void write(const TickInfo&) noexcept override {}
    int n = 0;
  } task;
  std::atomic<bool> stop{false};
  std::thread t([&] { loop.run(task, stop, 2000); });  // 2 s of simulated time
  std::int64_t sim_time = 0;
  for (int step = 0; step < 2000; ++step) {
    const std::int64_t d = clock.wait_for_sleeper();
    ASSERT_GE(d, 0);
    sim_time = d;  // the simulator would step its world to d here
    clock.advance_to_us(d);
  }
  t.join();
  clock.close();
  EXPECT_EQ(task.n, 2000);
  EXPECT_EQ(sim_time, 2'000'000);
  EXPECT_EQ(loop.stats().wake_latency_us.max_us(), 0);  // lockstep: every tick on time
}

TEST(LoopConfig, ValidationNamesTheKeyAndRange) {
  auto st = validate(LoopConfig{.rate_hz = 2000});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("loop.rate_hz: must be in [1, 1000]"), std::string::npos);
  auto pr = validate(LoopConfig{.rt_priority = 0});
  ASSERT_FALSE(pr.ok());
  EXPECT_NE(pr.error().message.find("loop.rt_priority: must be in [1, 99]"), std::string::npos);
  EXPECT_TRUE(validate(LoopConfig{.rate_hz = 1000}).ok());
  EXPECT_EQ(period_us(LoopConfig{.rate_hz = 250}), 4000);
}

TEST(Realtime, KernelDetectionReadsTheSysfsFlag) {
  grasp::testing::TempDir d;
  grasp::testing::touch(d.path() / "rt1", "1\n");
  grasp::testing::touch(d.path() / "rt0", "0\n");
  EXPECT_TRUE(kernel_is_realtime((d.path() / "rt1").string()));
  EXPECT_FALSE(kernel_is_realtime((d.path() / "rt0").string()));
  EXPECT_FALSE(kernel_is_realtime((d.path() / "absent").string()));
}

TEST(Realtime, MakeThreadRealtimeContinuesWhenNotPermitted) {
  // In a container or under qemu SCHED_FIFO/mlockall may be refused; either way it returns.
  RealtimeReport r;
  std::thread t(
      [&] { r = make_thread_realtime(LoopConfig{.rt_priority = 10, .lock_memory = false}, std::size_t{64} * 1024); });
  t.join();
  EXPECT_FALSE(r.memory_locked);  // not requested
  EXPECT_FALSE(r.summary().empty());
}
