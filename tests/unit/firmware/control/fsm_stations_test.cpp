// The task FSM across search stations and with the object memory, tick by tick (the units on their
// own: search_pattern_test.cpp, object_memory_test.cpp).
#include "fsm_rig.hpp"

namespace grasp::control::fsm_test {
namespace {

// --- multi-station search ---

ControlConfig stations_config(std::uint32_t n) {
  ControlConfig c = test_config();
  c.fsm.search_station_count = n;
  for (std::uint32_t i = 0; i < n; ++i) c.fsm.search_stations[i] = GantryTarget{0.12 + 0.12 * i, 0.08 + 0.04 * i, 0.30};
  return c;
}

void expect_at(const TickOutput& o, const GantryTarget& g) {
  EXPECT_NEAR(o.joints[idx(Joint::kGantryX)], g.x_m, 1e-9);
  EXPECT_NEAR(o.joints[idx(Joint::kGantryY)], g.y_m, 1e-9);
  EXPECT_NEAR(o.joints[idx(Joint::kGantryZ)], g.z_m, 1e-9);
}

// From a settled station with one empty frame seen, feed empty frames until the station changes.
TickOutput empty_until_station_change(Rig& r) {
  for (int i = 0; i < 1000; ++i) {
    TickOutput o = r.tick();
    if (o.has(kFlagStationChanged) || o.state != TaskState::kSearch) return o;
  }
  return r.last;
}

TEST(TaskFsmStations, SingleStationDefaultSearchesAtSearchPosition) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  expect_at(r.last, r.cfg.fsm.search_position);
  EXPECT_EQ(r.last.station, 0u);
}

TEST(TaskFsmStations, MovesToNextStationAfterNEmptyFrames) {
  Rig r(stations_config(3));
  r.drive_to(TaskState::kSearch);  // settled at station 0, one empty frame seen
  expect_at(r.last, r.cfg.fsm.search_stations[0]);
  for (int i = 2; i < r.cfg.fsm.terminate_missed_frames; ++i) {
    const TickOutput o = r.tick();
    ASSERT_EQ(o.state, TaskState::kSearch);
    EXPECT_EQ(o.station, 0u);
  }
  const TickOutput o = r.tick();  // the N-th empty frame
  EXPECT_EQ(o.state, TaskState::kSearch);
  EXPECT_TRUE(o.has(kFlagStationChanged));
  EXPECT_FALSE(o.has(kFlagTerminatedByMissedFrames));
  EXPECT_EQ(o.station, 1u);
  EXPECT_EQ(o.missed_frames, 0u);
  r.settle_search();
  expect_at(r.last, r.cfg.fsm.search_stations[1]);
}

TEST(TaskFsmStations, GantryTravelToTheNextStationIsSlewLimited) {
  Rig r(stations_config(2));
  r.drive_to(TaskState::kSearch);
  TickOutput prev = empty_until_station_change(r);
  ASSERT_TRUE(prev.has(kFlagStationChanged));
  const double slew = r.ctl.arm().limits(Joint::kGantryX).slew_per_tick;
  for (int i = 0; i < 20; ++i) {
    const TickOutput o = r.tick();
    EXPECT_LE(std::fabs(o.joints[idx(Joint::kGantryX)] - prev.joints[idx(Joint::kGantryX)]), slew + 1e-12);
    prev = o;
  }
}

TEST(TaskFsmStations, FramesCapturedWhileTravellingAreIgnored) {
  Rig r(stations_config(2));
  r.drive_to(TaskState::kSearch);
  ASSERT_TRUE(empty_until_station_change(r).has(kFlagStationChanged));
  // Still travelling: a box seen now describes the view on the way, not station 1.
  for (int i = 0; i < 5; ++i) {
    const TickOutput o = r.tick({small(0, 0.6, 0.5)});
    ASSERT_FALSE(o.has(kFlagStationReady));
    EXPECT_EQ(o.state, TaskState::kSearch);
    EXPECT_EQ(o.missed_frames, 0u);
  }
}

TEST(TaskFsmStations, DoneOnlyAfterEveryStationCameUpEmpty) {
  Rig r(stations_config(3));
  r.drive_to(TaskState::kSearch);
  int changes = 0;
  for (int i = 0; i < 20000 && r.last.state == TaskState::kSearch; ++i) {
    if (r.tick().has(kFlagStationChanged)) ++changes;
  }
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_TRUE(r.last.has(kFlagTerminatedByMissedFrames));
  EXPECT_EQ(changes, 2);
  EXPECT_EQ(r.last.station, 2u);
}

TEST(TaskFsmStations, SightingRestartsTheRunOfEmptyStations) {
  Rig r(stations_config(2));
  r.drive_to(TaskState::kSearch);
  ASSERT_TRUE(empty_until_station_change(r).has(kFlagStationChanged));  // station 0 empty (1 of 2)
  r.settle_search();
  EXPECT_EQ(r.tick({small(0, 0.7, 0.5)}).state, TaskState::kAlign);  // something at station 1,
  r.tick({small()});
  EXPECT_EQ(r.tick({small()}).state, TaskState::kApproach);  // centred on,
  ASSERT_TRUE(r.run_until(TaskState::kSearch));              // ... lost again
  r.settle_search();
  r.tick();
  // Station 1 now comes up empty: that is 1 of 2 again, so the search goes on at station 0.
  const TickOutput o = empty_until_station_change(r);
  EXPECT_EQ(o.state, TaskState::kSearch);
  EXPECT_EQ(o.station, 0u);
  r.settle_search();
  r.tick();
  EXPECT_EQ(empty_until_station_change(r).state, TaskState::kDone);
}

TEST(TaskFsmStations, DetectionAtStationIsPursuedThere) {
  Rig r(stations_config(3));
  r.drive_to(TaskState::kSearch);
  ASSERT_TRUE(empty_until_station_change(r).has(kFlagStationChanged));
  r.settle_search();
  const GantryTarget& st = r.cfg.fsm.search_stations[1];
  const TickOutput a = r.tick({small(0, 0.6, 0.5)});
  EXPECT_EQ(a.state, TaskState::kAlign);
  EXPECT_EQ(a.station, 1u);
  EXPECT_EQ(r.tick({small()}).state, TaskState::kAlign);
  EXPECT_EQ(r.tick({small()}).state, TaskState::kApproach);
  for (int i = 0; i < 3; ++i) r.tick({small()});
  const TickOutput g = r.tick({big()});
  EXPECT_EQ(g.state, TaskState::kGrasp);
  // Approach descends along z from station 1; x and y stay there.
  EXPECT_NEAR(g.joints[idx(Joint::kGantryX)], st.x_m, 1e-9);
  EXPECT_NEAR(g.joints[idx(Joint::kGantryY)], st.y_m, 1e-9);
  EXPECT_LT(g.joints[idx(Joint::kGantryZ)], st.z_m);
  // After the delivery the search resumes at the station that had something.
  ASSERT_TRUE(r.run_until(TaskState::kDone));
  EXPECT_EQ(r.last.placed_total, 1u);
}

TEST(TaskFsmStations, SearchResumesAtTheSameStationAfterAPlacement) {
  Rig r(stations_config(3));
  r.drive_to(TaskState::kSearch, make_task(1, 0));
  ASSERT_TRUE(empty_until_station_change(r).has(kFlagStationChanged));
  r.settle_search();
  r.tick({small()});
  r.tick({small()});
  ASSERT_EQ(r.tick({big()}).state, TaskState::kGrasp);
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_EQ(r.last.placed_total, 1u);
  EXPECT_EQ(r.last.station, 1u);
  r.settle_search();
  expect_at(r.last, r.cfg.fsm.search_stations[1]);
}

TEST(TaskFsmStations, StationTimeoutAbandonsAStationWhereNothingGetsGrasped) {
  ControlConfig cfg = stations_config(2);
  cfg.fsm.station_timeout_us = 600'000;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const std::int64_t t0 = r.now;
  ASSERT_EQ(r.tick({small(0, 0.9, 0.5)}).state, TaskState::kAlign);
  // The box never centres (say, beyond the yaw limit): ALIGN forever without the timeout.
  TickOutput o = r.last;
  while (o.state == TaskState::kAlign && r.now - t0 < 2'000'000) o = r.tick({small(0, 0.9, 0.5)});
  EXPECT_EQ(o.state, TaskState::kSearch);
  EXPECT_TRUE(o.has(kFlagStationChanged));
  EXPECT_EQ(o.station, 1u);
  // Counted from when the gantry settled at the station (just before t0), not from start().
  EXPECT_GE(r.now - t0, cfg.fsm.station_timeout_us - 3 * kTickUs);
  EXPECT_LE(r.now - t0, cfg.fsm.station_timeout_us + kTickUs);
}

TEST(TaskFsmStations, ExhaustedApproachMovesOnWhenNotGraspingFromThereWithoutObjectMemory) {
  ControlConfig cfg = stations_config(2);
  cfg.fsm.grasp_when_exhausted = false;
  cfg.fsm.max_object_attempts = 0;
  Rig r(cfg);
  r.drive_to(TaskState::kApproach);
  // The box never grows to tau_close: the target is beyond reach from station 0.
  bool exhausted = false;
  for (int i = 0; i < 5000 && r.last.state == TaskState::kApproach; ++i)
    exhausted |= r.tick({small()}).has(kFlagApproachExhausted);
  EXPECT_TRUE(exhausted);
  EXPECT_EQ(r.last.state, TaskState::kRelease);  // raise with the claw open, no grasp
  EXPECT_FALSE(r.last.has(kFlagGraspMissed));
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_TRUE(r.last.has(kFlagStationChanged));
  EXPECT_EQ(r.last.station, 1u);
  EXPECT_EQ(r.last.placed_total, 0u);
}

// --- object memory: give up on an object by where it was seen ---

// An object fixed on the table at (x, y): the eye-in-hand camera sees it move as the arm turns
// (image_point, the same camera model the memory uses), and grow as the approach axis descends.
struct WorldObject {
  double x_m = 0.32;
  double y_m = 0.45;
  std::uint8_t group = 0;
};

CameraMount mount_of(const ControlConfig& c) { return camera_mount(c.fsm); }
ArmView view_of(const ControlConfig& c, const JointVector& q) { return arm_view(q, c.controller); }

// The frame is captured half a tick ago, i.e. at the previous tick's command.
std::vector<Observation> seen(const Rig& r, std::initializer_list<WorldObject> objects) {
  std::vector<Observation> out;
  const JointVector& q = r.last.joints;
  const double z = q[idx(Joint::kGantryZ)];
  const double size = std::clamp(0.1 + 2.0 * (0.35 - z), 0.1, 0.6);
  for (const WorldObject& w : objects) {
    const auto uv = image_point(view_of(r.cfg, q), mount_of(r.cfg), Eigen::Vector3d(w.x_m, w.y_m, 0.0));
    if (!uv || uv->x() < 0.0 || uv->x() > 1.0 || uv->y() < 0.0 || uv->y() > 1.0) continue;
    out.push_back(Observation{w.group, Box{uv->x(), uv->y(), size, size}, 0.9});
  }
  return out;
}

struct Tally {
  int acquisitions = 0;  // SEARCH -> ALIGN
  int grasps = 0;        // entries into GRASP
  int ignored_frames = 0;
};

// Ticks until `until` (or max ticks), showing `objects` in every frame.
Tally run_seeing(Rig& r, std::initializer_list<WorldObject> objects, TaskState until, int max = 60000) {
  Tally t;
  for (int i = 0; i < max && r.last.state != until; ++i) {
    const TaskState before = r.last.state;
    const TickOutput o = r.tick(seen(r, objects));
    if (before == TaskState::kSearch && o.state == TaskState::kAlign) ++t.acquisitions;
    if (before != TaskState::kGrasp && o.state == TaskState::kGrasp) ++t.grasps;
    if (o.ignored_observations > 0) ++t.ignored_frames;
  }
  return t;
}

// The search looks down at the table: with the default -30 degrees the camera would look up.
ControlConfig memory_config() {
  ControlConfig c = test_config();
  c.fsm.max_object_attempts = 3;
  c.fsm.object_match_m = 0.04;
  c.fsm.search_pitch_deg = 35.0;
  return c;
}

TEST(TaskFsmObjectMemory, OutOfReachObjectIsGivenUpAndTheTaskEnds) {
  ControlConfig cfg = memory_config();
  cfg.fsm.grasp_when_exhausted = false;
  cfg.fsm.tau_close = 0.9;  // never close: beyond reach
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const Tally t = run_seeing(r, {WorldObject{}}, TaskState::kDone);
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_TRUE(r.last.has(kFlagTerminatedByMissedFrames));
  EXPECT_EQ(t.acquisitions, 1);  // given up at once: out of reach from this station
  EXPECT_EQ(t.grasps, 0);
  EXPECT_GT(t.ignored_frames, 0);
  EXPECT_EQ(r.last.objects_given_up, 1u);
  EXPECT_EQ(r.last.placed_total, 0u);
}

TEST(TaskFsmObjectMemory, ObjectMissedEveryTimeIsGivenUpAfterMaxAttempts) {
  ControlConfig cfg = memory_config();
  cfg.fsm.verify_frames = 2;        // the camera sees it left on the table after each LIFT
  cfg.fsm.max_grasp_retries = 100;  // so the station is not given up first
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  bool flagged = false;
  Tally t;
  for (int i = 0; i < 100000 && r.last.state != TaskState::kDone; ++i) {
    const TaskState before = r.last.state;
    const TickOutput o = r.tick(seen(r, {WorldObject{}}));
    if (before == TaskState::kSearch && o.state == TaskState::kAlign) ++t.acquisitions;
    if (before != TaskState::kGrasp && o.state == TaskState::kGrasp) ++t.grasps;
    flagged |= o.has(kFlagObjectGivenUp);
  }
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_EQ(t.acquisitions, 3);
  EXPECT_EQ(t.grasps, 3);
  EXPECT_TRUE(flagged);
  EXPECT_EQ(r.last.objects_given_up, 1u);
  EXPECT_EQ(r.last.placed_total, 0u);
}

TEST(TaskFsmObjectMemory, WithoutMemoryOnlyTheStationRetryLimitEndsTheAttempts) {
  ControlConfig cfg = memory_config();
  cfg.fsm.max_object_attempts = 0;
  cfg.fsm.verify_frames = 2;
  cfg.fsm.max_grasp_retries = 10;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const Tally t = run_seeing(r, {WorldObject{}}, TaskState::kDone);
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_EQ(t.grasps, 11);  // max_grasp_retries + 1, then the (only) station is given up
  EXPECT_EQ(r.last.objects_given_up, 0u);
}

TEST(TaskFsmObjectMemory, AnotherObjectElsewhereIsStillPursued) {
  ControlConfig cfg = memory_config();
  cfg.fsm.grasp_when_exhausted = false;
  cfg.fsm.tau_close = 0.9;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const WorldObject a{};
  run_seeing(r, {a}, TaskState::kRelease);
  ASSERT_TRUE(r.run_until(TaskState::kSearch, 2000, [&](Rig& rr) { return rr.tick(seen(rr, {a})); }));
  // Back at the station, b (10 cm to the side) appears next to the given-up a.
  const WorldObject b{0.22, 0.45, 0};
  const Tally t = run_seeing(r, {a, b}, TaskState::kAlign);
  ASSERT_EQ(r.last.state, TaskState::kAlign);
  EXPECT_GT(t.ignored_frames, 0);
  // The target is b: centring on it turns the arm toward b's side (x < a's).
  for (int i = 0; i < 50 && r.last.state == TaskState::kAlign; ++i) r.tick(seen(r, {a, b}));
  const auto at = table_point(view_of(cfg, r.last.joints), mount_of(cfg), 0.5, 0.5, 0.0);
  ASSERT_TRUE(at);
  EXPECT_NEAR(at->x(), b.x_m, 0.03);
  EXPECT_NEAR(at->y(), b.y_m, 0.03);
}

TEST(TaskFsmObjectMemory, AnObjectGivenUpAtOneStationIsTriedAgainFromAnother) {
  ControlConfig cfg = stations_config(2);
  cfg.fsm.max_object_attempts = 3;
  cfg.fsm.search_pitch_deg = 35.0;
  cfg.fsm.grasp_when_exhausted = false;
  cfg.fsm.tau_close = 0.9;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const WorldObject a{};
  // Given up at station 0 (out of reach from there), the sweep there comes up empty and moves to
  // station 1, which may reach it.
  int acquisitions_at_1 = 0;
  for (int i = 0; i < 60000 && r.last.state != TaskState::kDone && acquisitions_at_1 == 0; ++i) {
    const TaskState before = r.last.state;
    const TickOutput o = r.tick(seen(r, {a}));
    if (before == TaskState::kSearch && o.state == TaskState::kAlign && o.station == 1u) ++acquisitions_at_1;
  }
  EXPECT_EQ(acquisitions_at_1, 1);
  EXPECT_EQ(r.last.objects_given_up, 1u);
}

TEST(TaskFsmObjectMemory, AnObjectThatKeepsSlippingIsIgnoredFromEveryStation) {
  ControlConfig cfg = stations_config(2);
  cfg.fsm.max_object_attempts = 3;
  cfg.fsm.search_pitch_deg = 35.0;
  cfg.fsm.verify_frames = 2;                                    // seen left on the table after each LIFT
  cfg.fsm.max_grasp_retries = 100;                              // so station 0 is not given up first
  cfg.fsm.search_stations[1] = GantryTarget{0.20, 0.12, 0.30};  // sees the object too
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const WorldObject a{0.20, 0.40, 0};
  int grasps = 0, acquisitions_at_1 = 0, ignored_at_1 = 0;
  for (int i = 0; i < 100000 && r.last.state != TaskState::kDone; ++i) {
    const TaskState before = r.last.state;
    const TickOutput o = r.tick(seen(r, {a}));
    if (before != TaskState::kGrasp && o.state == TaskState::kGrasp) ++grasps;
    if (before == TaskState::kSearch && o.state == TaskState::kAlign && o.station == 1u) ++acquisitions_at_1;
    if (o.station == 1u && o.ignored_observations > 0) ++ignored_at_1;
  }
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_EQ(grasps, 3);
  EXPECT_EQ(acquisitions_at_1, 0);
  EXPECT_GT(ignored_at_1, 0);
}

TEST(TaskFsmObjectMemory, ObjectTimeoutGivesUpAnObjectThatNeverCentres) {
  ControlConfig cfg = memory_config();
  cfg.fsm.search_yaw_max_deg = 80.0;
  cfg.fsm.terminate_missed_frames = 200;  // the sweep reaches 80 degrees before the station is empty
  cfg.fsm.object_timeout_us = 500'000;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  // Far round to the right, 105 degrees from ahead: seen at the image edge from yaw 80, but the yaw
  // joint stops at 90, so it is never centred.
  const WorldObject beyond{0.30 + 0.39, 0.20 - 0.10, 0};
  run_seeing(r, {beyond}, TaskState::kAlign);
  ASSERT_EQ(r.last.state, TaskState::kAlign);
  const std::int64_t t0 = r.now;
  const Tally t = run_seeing(r, {beyond}, TaskState::kDone);
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_EQ(t.acquisitions, 0);  // never acquired again
  EXPECT_EQ(r.last.objects_given_up, 1u);
  EXPECT_GE(r.now - t0, cfg.fsm.object_timeout_us - 2 * kTickUs);
}

}  // namespace
}  // namespace grasp::control::fsm_test
