#include "grasp/session/backoff.hpp"

#include <gtest/gtest.h>

#include "grasp/session/watchdog.hpp"

namespace grasp::session {
namespace {

constexpr BackoffConfig kNoJitter{100, 1'000, 2.0, 0.0};

TEST(Backoff, DoublesFromInitialUpToTheCeiling) {
  Backoff b(kNoJitter);
  EXPECT_EQ(b.next_delay_ms(0.3), 100);
  EXPECT_EQ(b.next_delay_ms(0.3), 200);
  EXPECT_EQ(b.next_delay_ms(0.3), 400);
  EXPECT_EQ(b.next_delay_ms(0.3), 800);
  EXPECT_EQ(b.next_delay_ms(0.3), 1'000);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(b.next_delay_ms(0.3), 1'000);  // no overflow after many failures
}

TEST(Backoff, JitterOnlyShortensAndStaysWithinItsFraction) {
  const BackoffConfig cfg{100, 10'000, 2.0, 0.5};
  Backoff lo(cfg), hi(cfg);
  for (int i = 0; i < 6; ++i) {
    const double base = 100.0 * (1 << i);
    const auto d_lo = lo.next_delay_ms(0.0);
    const auto d_hi = hi.next_delay_ms(0.999999);
    EXPECT_EQ(d_lo, static_cast<std::int64_t>(base));
    EXPECT_GE(d_hi, static_cast<std::int64_t>(base * 0.5));
    EXPECT_LT(d_hi, d_lo);
  }
}

TEST(Backoff, ResetStartsAgainAtInitialDelay) {
  Backoff b(kNoJitter);
  b.next_delay_ms(0);
  b.next_delay_ms(0);
  EXPECT_EQ(b.failures(), 2u);
  b.reset();
  EXPECT_EQ(b.next_delay_ms(0), 100);
}

TEST(Backoff, OutOfRangeRandomnessIsClamped) {
  Backoff b(BackoffConfig{100, 1'000, 2.0, 1.0});
  EXPECT_GE(b.next_delay_ms(5.0), 1);  // u clamped below 1: never a zero delay
  EXPECT_EQ(Backoff(BackoffConfig{100, 1'000, 2.0, 1.0}).next_delay_ms(-3.0), 100);
}

TEST(Backoff, ValidateNamesTheOffendingKey) {
  auto s = validate(BackoffConfig{100, 50, 2.0, 0.1});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("backoff.max_ms"), std::string::npos);
  s = validate(BackoffConfig{100, 500, 0.5, 0.1});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("backoff.multiplier"), std::string::npos);
  s = validate(BackoffConfig{100, 500, 2.0, 1.5});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("backoff.jitter"), std::string::npos);
  EXPECT_TRUE(validate(BackoffConfig{}).ok());
}

TEST(Watchdog, LostOnlyAfterMissLimitPeriodsWithoutReception) {
  Watchdog w(HeartbeatConfig{200, 3});
  w.start(1'000'000);
  EXPECT_FALSE(w.lost(1'000'000 + 600'000));  // exactly 3 periods: not yet
  EXPECT_TRUE(w.lost(1'000'000 + 600'001));
  w.on_receive(1'500'000);
  EXPECT_FALSE(w.lost(1'000'000 + 600'001));
  EXPECT_TRUE(w.lost(1'500'000 + 600'001));
}

TEST(Watchdog, HeartbeatDueOncePerPeriodWithoutBurstAfterStall) {
  Watchdog w(HeartbeatConfig{200, 3});
  w.start(0);
  EXPECT_TRUE(w.heartbeat_due(0));
  EXPECT_FALSE(w.heartbeat_due(199'999));
  EXPECT_TRUE(w.heartbeat_due(200'000));
  EXPECT_TRUE(w.heartbeat_due(1'000'000));  // a stall of several periods: one heartbeat, not five
  EXPECT_FALSE(w.heartbeat_due(1'100'000));
  EXPECT_TRUE(w.heartbeat_due(1'200'000));
}

TEST(Watchdog, OlderReceptionTimeDoesNotMoveLastRxBack) {
  Watchdog w(HeartbeatConfig{200, 3});
  w.start(500);
  w.on_receive(400);
  EXPECT_EQ(w.last_rx_us(), 500);
}

}  // namespace
}  // namespace grasp::session
