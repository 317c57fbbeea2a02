// The task FSM's search pattern on its own: stations and their targets, the yaw sweep as a
// function of time, which frames show the station, and when the search is exhausted. The FSM's
// use of it is in fsm_test.cpp (TaskFsmStations).
#include "grasp/control/search_pattern.hpp"

#include <gtest/gtest.h>

namespace grasp::control {
namespace {

constexpr std::int64_t kPeriodUs = 8'000'000;

FsmConfig stations_config(std::uint32_t n) {
  FsmConfig f;
  f.search_yaw_min_deg = -60.0;
  f.search_yaw_max_deg = 60.0;
  f.search_period_us = kPeriodUs;
  f.search_station_count = n;
  for (std::uint32_t i = 0; i < kMaxSearchStations; ++i) {
    f.search_stations[i] = GantryTarget{0.1 + 0.05 * i, 0.2, 0.3};
  }
  return f;
}

void expect_target(const SearchPattern& sp, const GantryTarget& g) {
  EXPECT_DOUBLE_EQ(sp.station_target().x_m, g.x_m);
  EXPECT_DOUBLE_EQ(sp.station_target().y_m, g.y_m);
  EXPECT_DOUBLE_EQ(sp.station_target().z_m, g.z_m);
}

TEST(SearchPattern, NoStationsConfiguredMeansTheSearchPositionAlone) {
  FsmConfig f = stations_config(0);
  f.search_position = GantryTarget{0.31, 0.21, 0.33};
  SearchPattern sp(f);
  sp.reset();
  EXPECT_EQ(sp.station_count(), 1u);
  EXPECT_EQ(sp.station(), 0u);
  expect_target(sp, f.search_position);
}

TEST(SearchPattern, StationCountIsCappedAtTheMaximum) {
  SearchPattern sp(stations_config(kMaxSearchStations + 4));
  EXPECT_EQ(sp.station_count(), kMaxSearchStations);
}

TEST(SearchPattern, SweepHoldsMidRangeUntilTheGantryHasSettled) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  sp.restart_sweep(0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(0), 0.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(kPeriodUs / 4), 0.0);
}

TEST(SearchPattern, SweepIsATriangleWaveFromMidRangeOnceSettled) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  const std::int64_t t0 = 1'000'000;
  sp.settled_at(t0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(t0), 0.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(t0 + kPeriodUs / 8), 30.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(t0 + kPeriodUs / 4), 60.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(t0 + kPeriodUs / 2), 0.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(t0 + 3 * kPeriodUs / 4), -60.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(t0 + kPeriodUs), 0.0);
  for (std::int64_t t = t0; t < t0 + 2 * kPeriodUs; t += 123'457) {
    EXPECT_GE(sp.sweep_yaw_at(t), -60.0);
    EXPECT_LE(sp.sweep_yaw_at(t), 60.0);
  }
}

TEST(SearchPattern, SweepBeforeItStartedHoldsMidRange) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  sp.settled_at(1'000'000);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(999'999), 0.0);
}

TEST(SearchPattern, RestartedSweepStartsAgainFromMidRange) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  sp.settled_at(0);
  ASSERT_DOUBLE_EQ(sp.sweep_yaw_at(kPeriodUs / 4), 60.0);
  sp.restart_sweep(kPeriodUs / 4);
  EXPECT_EQ(sp.sweep_start_us(), kPeriodUs / 4);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(kPeriodUs / 4), 0.0);
  EXPECT_DOUBLE_EQ(sp.sweep_yaw_at(kPeriodUs / 2), 60.0);
}

TEST(SearchPattern, OnlyFramesCapturedAfterSettlingShowTheStation) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  EXPECT_FALSE(sp.ready());
  EXPECT_FALSE(sp.shows_station(5'000));
  sp.settled_at(1'000);
  EXPECT_TRUE(sp.ready());
  EXPECT_FALSE(sp.shows_station(999));
  EXPECT_TRUE(sp.shows_station(1'000));
  sp.left();
  EXPECT_FALSE(sp.ready());
  EXPECT_FALSE(sp.shows_station(5'000));
}

TEST(SearchPattern, EmptyStationMovesOnToTheNextWhichMustSettleAgain) {
  const FsmConfig f = stations_config(3);
  SearchPattern sp(f);
  sp.reset();
  sp.settled_at(0);
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_EQ(sp.station(), 1u);
  EXPECT_FALSE(sp.ready());
  expect_target(sp, f.search_stations[1]);
}

TEST(SearchPattern, ExhaustedOnlyWhenEveryStationInARowCameUpEmpty) {
  SearchPattern sp(stations_config(3));
  sp.reset();
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_EQ(sp.station(), 2u);
  EXPECT_TRUE(sp.mark_empty());
  EXPECT_EQ(sp.station(), 2u);  // the search is over where it was
}

TEST(SearchPattern, SingleStationIsExhaustedByOneEmptyRun) {
  SearchPattern sp(stations_config(0));
  sp.reset();
  EXPECT_TRUE(sp.mark_empty());
}

TEST(SearchPattern, ObjectCentredOnRestartsTheRunOfEmptyStations) {
  SearchPattern sp(stations_config(3));
  sp.reset();
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_FALSE(sp.mark_empty());
  sp.not_empty();
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_EQ(sp.station(), 1u);  // wrapped round: 2 -> 0 -> 1
  EXPECT_TRUE(sp.mark_empty());
}

TEST(SearchPattern, DeliveryRestartsTheRunOfEmptyStations) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  EXPECT_FALSE(sp.mark_empty());
  sp.delivered(0);
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_TRUE(sp.mark_empty());
}

TEST(SearchPattern, StationTimesOutCountedFromWhenTheGantryFirstSettledThere) {
  FsmConfig f = stations_config(2);
  f.station_timeout_us = 1'000;
  SearchPattern sp(f);
  sp.reset();
  EXPECT_FALSE(sp.timed_out(1'000'000));  // not there yet: the clock has not started
  sp.settled_at(100);
  EXPECT_FALSE(sp.timed_out(1'099));
  EXPECT_TRUE(sp.timed_out(1'100));
  sp.left();
  sp.settled_at(600);  // settling again at the same station does not restart its clock
  EXPECT_TRUE(sp.timed_out(1'100));
}

TEST(SearchPattern, DeliveryRestartsTheStationClock) {
  FsmConfig f = stations_config(2);
  f.station_timeout_us = 1'000;
  SearchPattern sp(f);
  sp.reset();
  sp.settled_at(0);
  sp.delivered(900);
  EXPECT_FALSE(sp.timed_out(1'899));
  EXPECT_TRUE(sp.timed_out(1'900));
}

TEST(SearchPattern, NextStationHasItsOwnClock) {
  FsmConfig f = stations_config(2);
  f.station_timeout_us = 1'000;
  SearchPattern sp(f);
  sp.reset();
  sp.settled_at(0);
  ASSERT_FALSE(sp.mark_empty());
  EXPECT_FALSE(sp.timed_out(5'000));
  sp.settled_at(5'000);
  EXPECT_FALSE(sp.timed_out(5'999));
  EXPECT_TRUE(sp.timed_out(6'000));
}

TEST(SearchPattern, ZeroTimeoutNeverTimesOut) {
  SearchPattern sp(stations_config(2));
  sp.reset();
  sp.settled_at(0);
  EXPECT_FALSE(sp.timed_out(86'400'000'000));
}

TEST(SearchPattern, ResetReturnsToTheFirstStationUnsettled) {
  SearchPattern sp(stations_config(3));
  sp.reset();
  sp.settled_at(0);
  ASSERT_FALSE(sp.mark_empty());
  ASSERT_FALSE(sp.mark_empty());
  sp.reset();
  EXPECT_EQ(sp.station(), 0u);
  EXPECT_FALSE(sp.ready());
  EXPECT_FALSE(sp.mark_empty());  // the run of empty stations starts again too
  EXPECT_FALSE(sp.mark_empty());
  EXPECT_TRUE(sp.mark_empty());
}

}  // namespace
}  // namespace grasp::control
