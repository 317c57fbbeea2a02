#include <gtest/gtest.h>

#include <thread>

#include "grasp/hal/clock.hpp"
#include "grasp/hal/latest_box.hpp"

using namespace grasp::hal;

TEST(ManualClock, SleepJumpsToTheDeadlineInstantly) {
  ManualClock clock(1000);
  clock.sleep_until_us(21'000);
  EXPECT_EQ(clock.now_us(), 21'000);
  clock.sleep_until_us(5'000);  // in the past: time does not go backwards
  EXPECT_EQ(clock.now_us(), 21'000);
  EXPECT_EQ(clock.sleep_count(), 2u);
}

TEST(ManualClock, OvershootModelsLateWakeUps) {
  ManualClock clock(0);
  clock.set_sleep_overshoot_us(37);
  clock.sleep_until_us(20'000);
  EXPECT_EQ(clock.now_us(), 20'037);
}

TEST(ManualClock, OnSleepHookSeesTheStepAndCanAdvanceTime) {
  ManualClock clock(0);
  std::int64_t from = -1, to = -1;
  clock.set_on_sleep([&](std::int64_t f, std::int64_t t) {
    from = f;
    to = t;
  });
  clock.advance_us(300);
  clock.sleep_until_us(1000);
  EXPECT_EQ(from, 300);
  EXPECT_EQ(to, 1000);
}

TEST(SteadyClock, IsMonotonicAndReturnsAtOnceForPastDeadlines) {
  SteadyClock clock;
  const auto a = clock.now_us();
  clock.sleep_until_us(a - 1'000'000);
  const auto b = clock.now_us();
  EXPECT_GE(b, a);
  EXPECT_LT(b - a, 500'000);
}

TEST(LockstepClock, SleeperWakesOnlyWhenTheStepperAdvancesPastItsDeadline) {
  LockstepClock clock(0);
  std::vector<std::int64_t> woke;
  std::thread loop([&] {
    std::int64_t next = 0;
    for (int i = 0; i < 100; ++i) {
      next += 20'000;
      clock.sleep_until_us(next);
      woke.push_back(clock.now_us());
    }
  });
  int steps = 0;
  while (steps < 100) {
    const std::int64_t d = clock.wait_for_sleeper();
    ASSERT_GE(d, 0);
    clock.advance_to_us(d);
    ++steps;
  }
  loop.join();
  clock.close();
  ASSERT_EQ(woke.size(), 100u);
  for (std::size_t i = 0; i < woke.size(); ++i) EXPECT_EQ(woke[i], static_cast<std::int64_t>(i + 1) * 20'000);
  EXPECT_EQ(clock.wait_for_sleeper(), -1);  // closed
}

TEST(LockstepClock, CloseReleasesABlockedSleeper) {
  LockstepClock clock(0);
  std::thread t([&] { clock.sleep_until_us(1'000'000'000); });
  (void)clock.wait_for_sleeper();
  clock.close();
  t.join();
  EXPECT_EQ(clock.now_us(), 0);
}

TEST(LatestBox, ReaderGetsTheNewestValueAndOlderOnesAreDropped) {
  LatestBox<int> box(0);
  EXPECT_FALSE(box.refresh());
  box.put(1);
  box.put(2);
  box.put(3);
  EXPECT_TRUE(box.refresh());
  EXPECT_EQ(box.latest(), 3);
  EXPECT_FALSE(box.refresh());
  EXPECT_EQ(box.latest(), 3);
  EXPECT_EQ(box.published(), 3u);
}

TEST(LatestBox, ConcurrentReaderNeverSeesATornOrOlderValue) {
  struct Pair {
    std::uint64_t a = 0, b = 0;
  };
  LatestBox<Pair> box;
  constexpr std::uint64_t kN = 200'000;
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kN; ++i) {
      Pair& p = box.back();
      p.a = i;
      p.b = ~i;
      box.publish();
    }
  });
  std::uint64_t last = 0;
  while (last < kN) {
    if (!box.refresh()) continue;
    const Pair& p = box.latest();
    ASSERT_EQ(p.b, ~p.a);
    ASSERT_GT(p.a, last);
    last = p.a;
  }
  writer.join();
  EXPECT_EQ(last, kN);
}
