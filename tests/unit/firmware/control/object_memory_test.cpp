// The task FSM's object memory on its own: matching sightings to records, the give-up rules
// (everywhere after max attempts, or from one station), dropping given-up boxes from a frame,
// and the full table. The FSM's use of it is in fsm_test.cpp (TaskFsmObjectMemory).
#include "grasp/control/object_memory.hpp"

#include <limits>
#include <optional>

#include <gtest/gtest.h>

#include "grasp/control/table_point.hpp"

namespace grasp::control {
namespace {

FsmConfig memory_config(int max_attempts = 3) {
  FsmConfig f;
  f.max_object_attempts = max_attempts;
  f.object_match_m = 0.04;
  f.table_z_m = 0.0;
  return f;
}

// The gantry at a search station with the camera tilted down at the table.
ArmView looking_down() {
  ArmView v;
  v.x_m = 0.30;
  v.y_m = 0.20;
  v.z_m = 0.35;
  v.pitch_deg = 35.0;
  return v;
}

// The box whose centre the camera sees at table point (x, y), seen from `view`.
Observation box_at(const ArmView& view, double x_m, double y_m, std::uint8_t group = 0) {
  const std::optional<Eigen::Vector2d> uv =
      image_point(view, camera_mount(memory_config()), Eigen::Vector3d(x_m, y_m, 0.0));
  EXPECT_TRUE(uv.has_value());
  return Observation{group, Box{uv ? uv->x() : 0.5, uv ? uv->y() : 0.5, 0.1, 0.1}, 0.9};
}

TEST(ObjectMemory, ReSeenObjectMatchesItsRecordWithinTheMatchRadius) {
  ObjectMemory m(memory_config());
  const int first = m.find(0, Eigen::Vector2d(0.30, 0.40));
  EXPECT_EQ(m.find(0, Eigen::Vector2d(0.33, 0.40)), first);  // 3 cm away: the same object
  EXPECT_EQ(m.find(0, Eigen::Vector2d(0.30, 0.37)), first);
  EXPECT_EQ(m.size(), 1u);
}

TEST(ObjectMemory, SightingBeyondTheMatchRadiusIsANewObject) {
  ObjectMemory m(memory_config());
  const int first = m.find(0, Eigen::Vector2d(0.30, 0.40));
  const int second = m.find(0, Eigen::Vector2d(0.35, 0.40));  // 5 cm away
  EXPECT_NE(second, first);
  EXPECT_EQ(m.size(), 2u);
  EXPECT_DOUBLE_EQ(m.record(static_cast<std::size_t>(second)).at_m.x(), 0.35);
}

TEST(ObjectMemory, AnotherGroupAtTheSamePlaceIsAnotherObject) {
  ObjectMemory m(memory_config());
  const int a = m.find(0, Eigen::Vector2d(0.30, 0.40));
  const int b = m.find(1, Eigen::Vector2d(0.30, 0.40));
  EXPECT_NE(a, b);
  EXPECT_EQ(m.record(static_cast<std::size_t>(b)).group, 1);
}

TEST(ObjectMemory, SightingBetweenTwoRecordsMatchesTheNearer) {
  ObjectMemory m(memory_config());
  const int a = m.find(0, Eigen::Vector2d(0.30, 0.40));
  const int b = m.find(0, Eigen::Vector2d(0.36, 0.40));
  EXPECT_EQ(m.find(0, Eigen::Vector2d(0.335, 0.40)), b);  // 3.5 cm from a, 2.5 cm from b
  EXPECT_EQ(m.find(0, Eigen::Vector2d(0.325, 0.40)), a);
  EXPECT_EQ(m.size(), 2u);
}

TEST(ObjectMemory, ObservationIsPlacedOnTheTableFromTheView) {
  ObjectMemory m(memory_config());
  const ArmView view = looking_down();
  const int k = m.find(box_at(view, 0.32, 0.45), view);
  ASSERT_GE(k, 0);
  EXPECT_NEAR(m.record(static_cast<std::size_t>(k)).at_m.x(), 0.32, 1e-9);
  EXPECT_NEAR(m.record(static_cast<std::size_t>(k)).at_m.y(), 0.45, 1e-9);
}

TEST(ObjectMemory, ObservationWhoseRayMissesTheTableIsNotRemembered) {
  ObjectMemory m(memory_config());
  ArmView up = looking_down();
  up.pitch_deg = -60.0;  // the camera looks up: no ray reaches the table
  m.acquire(Observation{0, Box{0.5, 0.5, 0.1, 0.1}, 0.9}, up);
  EXPECT_EQ(m.current(), -1);
  EXPECT_EQ(m.size(), 0u);
}

TEST(ObjectMemory, ObjectIsGivenUpFromEveryStationAfterMaxAttempts) {
  ObjectMemory m(memory_config(3));
  for (int i = 0; i < 3; ++i) {
    m.acquire(0, Eigen::Vector2d(0.30, 0.40));
    m.begin_attempt();
    const bool given_up = m.end_attempt(/*station=*/0);
    EXPECT_EQ(given_up, i == 2) << "attempt " << i;
  }
  const ObjectMemory::Record& r = m.record(0);
  EXPECT_EQ(r.attempts, 3);
  EXPECT_TRUE(m.given_up_at(r, 0));
  EXPECT_TRUE(m.given_up_at(r, 5));
  EXPECT_EQ(m.given_up_count(), 1u);
  EXPECT_EQ(m.current(), -1);
}

TEST(ObjectMemory, AcquiringWithoutCentringIsNoAttempt) {
  ObjectMemory m(memory_config(1));
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  EXPECT_FALSE(m.end_attempt(0));  // lost before ALIGN -> APPROACH: nothing counted
  EXPECT_EQ(m.record(0).attempts, 0);
  EXPECT_FALSE(m.given_up_at(m.record(0), 0));
}

TEST(ObjectMemory, ObjectGivenUpAtOneStationIsStillEligibleAtAnother) {
  ObjectMemory m(memory_config());
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  m.begin_attempt();
  m.give_up_current(/*station=*/2, /*from_this_station_only=*/true);
  const ObjectMemory::Record& r = m.record(0);
  EXPECT_TRUE(m.given_up_at(r, 2));
  EXPECT_FALSE(m.given_up_at(r, 1));
  EXPECT_FALSE(m.given_up_at(r, 3));
  EXPECT_EQ(r.attempts, 1);  // its attempts elsewhere are not used up
  EXPECT_TRUE(m.end_attempt(2));
  EXPECT_EQ(m.given_up_count(), 1u);
}

TEST(ObjectMemory, AttemptEndedAtAnotherStationThanTheGiveUpIsNoGiveUp) {
  ObjectMemory m(memory_config());
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  m.give_up_current(/*station=*/2, /*from_this_station_only=*/true);
  EXPECT_FALSE(m.end_attempt(1));
  EXPECT_EQ(m.given_up_count(), 0u);
}

TEST(ObjectMemory, GivingUpEverywhereUsesUpTheAttempts) {
  ObjectMemory m(memory_config(3));
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  m.give_up_current(/*station=*/0, /*from_this_station_only=*/false);
  EXPECT_EQ(m.record(0).attempts, 3);
  EXPECT_TRUE(m.given_up_at(m.record(0), 7));
}

TEST(ObjectMemory, DeliveredObjectIsNoGiveUpButKeepsItsAttempt) {
  ObjectMemory m(memory_config(1));
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  m.begin_attempt();
  m.delivered();
  EXPECT_EQ(m.current(), -1);
  EXPECT_FALSE(m.end_attempt(0));  // nothing worked on any more
  EXPECT_EQ(m.given_up_count(), 0u);
  EXPECT_EQ(m.record(0).attempts, 1);  // a "delivery" of nothing cannot repeat for ever
}

TEST(ObjectMemory, MemoryOffRemembersNothingAsGivenUp) {
  ObjectMemory m(memory_config(0));
  EXPECT_FALSE(m.enabled());
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  m.begin_attempt();
  m.give_up_current(0, /*from_this_station_only=*/true);
  EXPECT_EQ(m.record(0).unreachable_from, 0u);
  EXPECT_FALSE(m.end_attempt(0));
  EXPECT_EQ(m.given_up_count(), 0u);
}

TEST(ObjectMemory, DropGivenUpRemovesOnlyBoxesOfObjectsGivenUpAtThisStation) {
  ObjectMemory m(memory_config());
  const ArmView view = looking_down();
  const Observation given_up = box_at(view, 0.30, 0.45);
  const Observation elsewhere = box_at(view, 0.40, 0.45);
  const Observation other_group = box_at(view, 0.30, 0.45, /*group=*/1);
  m.acquire(given_up, view);
  m.give_up_current(/*station=*/0, /*from_this_station_only=*/true);
  m.end_attempt(0);

  DetectionFrame in;
  in.capture_us = 1234;
  in.push(given_up);
  in.push(elsewhere);
  in.push(other_group);
  DetectionFrame out;
  EXPECT_EQ(m.drop_given_up(in, out, view, /*station=*/0), 1u);
  EXPECT_EQ(out.capture_us, 1234);
  ASSERT_EQ(out.count, 2u);
  EXPECT_DOUBLE_EQ(out.items[0].box.cx, elsewhere.box.cx);
  EXPECT_EQ(out.items[1].group, 1);

  EXPECT_EQ(m.drop_given_up(in, out, view, /*station=*/1), 0u);  // still eligible from station 1
  EXPECT_EQ(out.count, 3u);
}

TEST(ObjectMemory, DropGivenUpKeepsTheObjectWorkedOn) {
  ObjectMemory m(memory_config(1));
  const ArmView view = looking_down();
  const Observation o = box_at(view, 0.30, 0.45);
  m.acquire(o, view);
  m.begin_attempt();  // out of attempts, but still the one being worked on
  DetectionFrame in;
  in.capture_us = 0;
  in.push(o);
  DetectionFrame out;
  EXPECT_EQ(m.drop_given_up(in, out, view, 0), 0u);
  EXPECT_EQ(out.count, 1u);
  m.end_attempt(0);
  EXPECT_EQ(m.drop_given_up(in, out, view, 0), 1u);
  EXPECT_EQ(out.count, 0u);
}

TEST(ObjectMemory, DropGivenUpKeepsInvalidObservationsForTheSelectorToReject) {
  ObjectMemory m(memory_config());
  const ArmView view = looking_down();
  const Observation o = box_at(view, 0.30, 0.45);
  m.acquire(o, view);
  m.give_up_current(0, /*from_this_station_only=*/false);
  m.end_attempt(0);
  Observation invalid = o;
  invalid.logit = std::numeric_limits<double>::quiet_NaN();
  DetectionFrame in;
  in.capture_us = 0;
  in.push(invalid);
  DetectionFrame out;
  EXPECT_EQ(m.drop_given_up(in, out, view, 0), 0u);
  EXPECT_EQ(out.count, 1u);
}

// Fills the table with objects 10 cm apart along x; `attempted(i)` says which get an attempt.
template <typename Attempted>
void fill(ObjectMemory& m, Attempted attempted) {
  for (std::size_t i = 0; i < ObjectMemory::kMaxRecords; ++i) {
    m.acquire(0, Eigen::Vector2d(0.1 * static_cast<double>(i), 0.0));
    if (attempted(i)) m.begin_attempt();
    m.delivered();
  }
}

TEST(ObjectMemory, FullTableOverwritesARecordNeverAttemptedFirst) {
  ObjectMemory m(memory_config());
  fill(m, [](std::size_t i) { return i != 5; });
  ASSERT_EQ(m.size(), ObjectMemory::kMaxRecords);
  EXPECT_EQ(m.find(0, Eigen::Vector2d(0.0, 1.0)), 5);
  EXPECT_EQ(m.size(), ObjectMemory::kMaxRecords);
  EXPECT_DOUBLE_EQ(m.record(5).at_m.y(), 1.0);
  EXPECT_EQ(m.record(5).attempts, 0);
}

TEST(ObjectMemory, FullTableOfAttemptedRecordsOverwritesTheOldest) {
  ObjectMemory m(memory_config());
  fill(m, [](std::size_t) { return true; });
  m.acquire(0, Eigen::Vector2d(0.0, 1.0));
  EXPECT_EQ(m.current(), 0);
  m.begin_attempt();
  EXPECT_EQ(m.find(0, Eigen::Vector2d(0.0, 2.0)), 1);  // the next oldest
}

TEST(ObjectMemory, ClearForgetsRecordsAndGiveUps) {
  ObjectMemory m(memory_config(1));
  m.acquire(0, Eigen::Vector2d(0.30, 0.40));
  m.begin_attempt();
  m.end_attempt(0);
  ASSERT_EQ(m.given_up_count(), 1u);
  m.clear();
  EXPECT_EQ(m.size(), 0u);
  EXPECT_EQ(m.current(), -1);
  EXPECT_EQ(m.given_up_count(), 0u);
}

}  // namespace
}  // namespace grasp::control
