// The task FSM's carrying states, tick by tick: GRASP, LIFT (with the missed-grasp check), PLACE
// (place slots) and RELEASE.
#include "fsm_rig.hpp"

namespace grasp::control::fsm_test {
namespace {

TEST(TaskFsm, GraspClosesClawAndLiftsAfterGraspTime) {
  Rig r;
  r.drive_to(TaskState::kGrasp);
  const std::int64_t entered = r.now;
  double claw = r.last.joints[idx(Joint::kClaw)];
  while (r.now + kTickUs - entered < r.cfg.fsm.grasp_us) {
    const TickOutput o = r.tick();
    ASSERT_EQ(o.state, TaskState::kGrasp);
    EXPECT_GE(o.joints[idx(Joint::kClaw)], claw);
    claw = o.joints[idx(Joint::kClaw)];
  }
  const TickOutput o = r.tick();
  EXPECT_EQ(o.state, TaskState::kLift);
  EXPECT_EQ(o.joints[idx(Joint::kClaw)], 1.0);
}

TEST(TaskFsm, GraspWaitsForClawToCloseEvenAfterGraspTime) {
  ControlConfig cfg = test_config();
  cfg.arm.joints[idx(Joint::kClaw)].slew_per_tick = 0.01;  // 100 ticks to close
  Rig r(cfg);
  r.drive_to(TaskState::kGrasp);
  for (int i = 0; i < 90; ++i) ASSERT_EQ(r.tick().state, TaskState::kGrasp) << i;
  ASSERT_TRUE(r.run_until(TaskState::kLift, 20));
  EXPECT_NEAR(r.last.joints[idx(Joint::kClaw)], 1.0, 1e-9);
}

TEST(TaskFsm, GraspLiftsAsSoonAsGripperReportsHolding) {
  Rig r;
  r.drive_to(TaskState::kGrasp);
  EXPECT_EQ(r.tick().state, TaskState::kGrasp);
  r.in.gripper = GripperState::kHolding;
  EXPECT_EQ(r.tick().state, TaskState::kLift);
}

TEST(TaskFsm, GraspMissedOpensClawAndSearchesAgain) {
  Rig r;
  r.drive_to(TaskState::kGrasp);
  r.tick();
  r.in.gripper = GripperState::kClosedEmpty;
  const TickOutput o = r.tick();
  EXPECT_EQ(o.state, TaskState::kRelease);
  EXPECT_TRUE(o.has(kFlagGraspMissed));
  r.in.gripper = GripperState::kUnknown;
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_EQ(r.last.placed_total, 0u);
  EXPECT_EQ(r.last.joints[idx(Joint::kClaw)], 0.0);
}

TEST(TaskFsm, LiftPlaceReleaseDeliversToPlaceTargetThenDone) {
  Rig r;
  const Task t = make_task(1);
  r.drive_to(TaskState::kLift, t);
  ASSERT_TRUE(r.run_until(TaskState::kPlace));
  EXPECT_NEAR(r.last.joints[idx(Joint::kGantryZ)], r.cfg.fsm.lift_to, 1e-9);
  ASSERT_TRUE(r.run_until(TaskState::kRelease));
  const GantryTarget& p = t.groups[0].place_target;
  EXPECT_NEAR(r.last.joints[idx(Joint::kGantryX)], p.x_m, 1e-9);
  EXPECT_NEAR(r.last.joints[idx(Joint::kGantryY)], p.y_m, 1e-9);
  EXPECT_NEAR(r.last.joints[idx(Joint::kGantryZ)], p.z_m, 1e-9);
  EXPECT_EQ(r.last.joints[idx(Joint::kClaw)], 1.0);  // still holding on arrival
  ASSERT_TRUE(r.run_until(TaskState::kDone));
  EXPECT_EQ(r.last.placed_total, 1u);
}

TEST(TaskFsm, ReleaseMovesOnToNextUnresolvedGroup) {
  Rig r;
  r.drive_to(TaskState::kRelease, make_task(2));
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_EQ(r.last.placed_total, 1u);
  r.settle_search();
  // Group 0 is resolved: its objects are no longer targets.
  EXPECT_EQ(r.tick({small(0)}).state, TaskState::kSearch);
  const TickOutput o = r.tick({small(0), small(1, 0.5, 0.5, 0.3)});
  EXPECT_EQ(o.state, TaskState::kAlign);
  EXPECT_EQ(o.target.group, 1);
}

TEST(TaskFsm, UncountedGroupEndsByMissedFrames) {
  Rig r;
  r.drive_to(TaskState::kRelease, make_task(1, 0));
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  r.settle_search();
  for (int i = 1; i < r.cfg.fsm.terminate_missed_frames; ++i) EXPECT_EQ(r.tick().state, TaskState::kSearch);
  EXPECT_EQ(r.tick().state, TaskState::kDone);
}

// --- missed-grasp detection without gripper feedback ---

ControlConfig verify_config() {
  ControlConfig c = test_config();
  c.fsm.verify_frames = 2;
  c.fsm.verify_radius = 0.15;
  c.fsm.verify_area_ratio = 0.5;
  c.fsm.max_grasp_retries = 1;
  return c;
}

// Tick with `obs` in every frame until the state leaves LIFT.
TickOutput lift_seeing(Rig& r, std::initializer_list<Observation> obs) {
  for (int i = 0; i < 2000; ++i) {
    TickOutput o = r.tick(obs);
    if (o.state != TaskState::kLift) return o;
  }
  return r.last;
}

TEST(TaskFsmVerify, ObjectStillInTheClawAfterLiftIsCarried) {
  Rig r(verify_config());
  r.drive_to(TaskState::kLift);  // grasped on big(): centred, A = 0.25
  const TickOutput o = lift_seeing(r, {Observation{0, Box{0.52, 0.47, 0.45, 0.5}, 0.8}});
  EXPECT_EQ(o.state, TaskState::kPlace);
  EXPECT_TRUE(o.has(kFlagGraspVerified));
  EXPECT_NEAR(o.joints[idx(Joint::kGantryZ)], r.cfg.fsm.lift_to, 1e-9);  // looked from lift height
}

TEST(TaskFsmVerify, TargetLeftOnTheTableAfterLiftIsAMissAndIsRetried) {
  Rig r(verify_config());
  r.drive_to(TaskState::kLift);
  // Seen from higher up, the object that stayed on the table is small.
  const TickOutput o = lift_seeing(r, {small(0, 0.5, 0.6)});
  EXPECT_EQ(o.state, TaskState::kRelease);
  EXPECT_TRUE(o.has(kFlagGraspMissed));
  EXPECT_EQ(o.grasp_retries, 1u);
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_EQ(r.last.placed_total, 0u);
  EXPECT_EQ(r.last.joints[idx(Joint::kClaw)], 0.0);
  // ... and tried again: the target is pursued from the search.
  r.settle_search();
  EXPECT_EQ(r.tick({small()}).state, TaskState::kAlign);
}

TEST(TaskFsmVerify, AMissNeedsEveryVerifyFrame) {
  Rig r(verify_config());
  r.drive_to(TaskState::kLift);
  // Lift to the top first (frames during the lift do not count).
  while (r.last.state == TaskState::kLift && std::fabs(r.last.joints[idx(Joint::kGantryZ)] - r.cfg.fsm.lift_to) > 1e-9)
    r.tick({small(0, 0.5, 0.6)});
  for (int i = 0; i < 5; ++i) r.tick_same();  // settle_us, with a frame still fresh
  ASSERT_EQ(r.last.state, TaskState::kLift);
  EXPECT_EQ(r.tick({small(0, 0.5, 0.6)}).state, TaskState::kLift);  // 1 of 2 frames
  // The second frame sees it in the claw after all (the first was a false positive).
  const TickOutput o = r.tick({small(0, 0.5, 0.6), Observation{0, Box{0.5, 0.5, 0.5, 0.5}, 0.7}});
  EXPECT_EQ(o.state, TaskState::kPlace);
}

TEST(TaskFsmVerify, NothingSeenAfterLiftGivesTheBenefitOfTheDoubt) {
  Rig r(verify_config());
  r.drive_to(TaskState::kLift);
  const TickOutput o = lift_seeing(r, {});
  EXPECT_EQ(o.state, TaskState::kPlace);
  EXPECT_FALSE(o.has(kFlagGraspVerified));
}

TEST(TaskFsmVerify, OtherGroupsDoNotCountAsTheTarget) {
  Rig r(verify_config());
  r.drive_to(TaskState::kLift, make_task(2));
  const TickOutput o = lift_seeing(r, {small(1, 0.5, 0.6)});  // group 1; the target was group 0
  EXPECT_EQ(o.state, TaskState::kPlace);
}

TEST(TaskFsmVerify, GripperFeedbackSkipsTheCheck) {
  Rig r(verify_config());
  r.drive_to(TaskState::kGrasp);
  r.in.gripper = GripperState::kHolding;
  ASSERT_TRUE(r.run_until(TaskState::kPlace, 2000, [](Rig& rig) { return rig.tick({small(0, 0.5, 0.6)}); }));
}

TEST(TaskFsmVerify, RetriesExhaustedMoveToTheNextStation) {
  ControlConfig cfg = verify_config();
  cfg.fsm.search_station_count = 2;
  cfg.fsm.search_stations[0] = cfg.fsm.search_position;
  cfg.fsm.search_stations[1] = GantryTarget{0.45, 0.15, 0.35};
  Rig r(cfg);
  r.drive_to(TaskState::kLift);
  ASSERT_EQ(lift_seeing(r, {small(0, 0.5, 0.6)}).state, TaskState::kRelease);  // miss 1: retry here
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_EQ(r.last.station, 0u);
  r.settle_search();
  r.tick({small()});
  r.tick({small()});
  ASSERT_EQ(r.tick({big()}).state, TaskState::kGrasp);
  ASSERT_TRUE(r.run_until(TaskState::kLift));
  ASSERT_EQ(lift_seeing(r, {small(0, 0.5, 0.6)}).state, TaskState::kRelease);  // miss 2 > 1 retry
  ASSERT_TRUE(r.run_until(TaskState::kSearch));
  EXPECT_TRUE(r.last.has(kFlagStationChanged));
  EXPECT_EQ(r.last.station, 1u);
  EXPECT_EQ(r.last.grasp_retries, 0u);
}

TEST(TaskFsmVerify, GripperReportedMissesCountAsRetries) {
  ControlConfig cfg = test_config();
  cfg.fsm.max_grasp_retries = 0;  // the first miss gives the (only) station up
  Rig r(cfg);
  r.drive_to(TaskState::kGrasp);
  r.in.gripper = GripperState::kClosedEmpty;
  EXPECT_EQ(r.tick().state, TaskState::kRelease);
  r.in.gripper = GripperState::kUnknown;
  ASSERT_TRUE(r.run_until(TaskState::kDone));
  EXPECT_TRUE(r.last.has(kFlagTerminatedByMissedFrames));
  EXPECT_EQ(r.last.placed_total, 0u);
}

// --- place slots ---

TEST(TaskFsmPlaceSlots, SuccessiveObjectsOfAGroupGoToSuccessiveSlots) {
  ControlConfig cfg = test_config();
  cfg.fsm.max_object_attempts = 0;
  Rig r(cfg);
  Task task = make_task(1, 3);
  task.groups[0].place_slot_count = 2;
  task.groups[0].place_slots[0] = GantryTarget{0.20, 0.25, 0.30};
  task.groups[0].place_slots[1] = GantryTarget{0.40, 0.25, 0.30};
  r.drive_to(TaskState::kRelease, task);
  std::vector<double> released_x{r.last.joints[idx(Joint::kGantryX)]};
  for (int k = 1; k < 3; ++k) {
    ASSERT_TRUE(r.run_until(TaskState::kSearch));
    r.settle_search();
    r.tick({small()});
    r.tick({small()});
    ASSERT_EQ(r.tick({big()}).state, TaskState::kGrasp);
    ASSERT_TRUE(r.run_until(TaskState::kRelease));
    released_x.push_back(r.last.joints[idx(Joint::kGantryX)]);
  }
  ASSERT_EQ(released_x.size(), 3u);
  EXPECT_NEAR(released_x[0], 0.20, 1e-9);
  EXPECT_NEAR(released_x[1], 0.40, 1e-9);
  EXPECT_NEAR(released_x[2], 0.20, 1e-9);  // wraps around
  EXPECT_TRUE(r.run_until(TaskState::kDone));
  EXPECT_EQ(r.last.placed_total, 3u);
}

TEST(TaskFsmPlaceSlots, StartRefusesBadSlots) {
  Rig r;
  r.tick();
  Task task = make_task(1);
  task.groups[0].place_slot_count = 1;
  task.groups[0].place_slots[0] = GantryTarget{std::numeric_limits<double>::quiet_NaN(), 0.2, 0.2};
  EXPECT_FALSE(r.ctl.start(task, r.now));
  task.groups[0].place_slots[0] = GantryTarget{0.3, 0.2, 0.2};
  task.groups[0].place_slot_count = kMaxPlaceSlots + 1;
  EXPECT_FALSE(r.ctl.start(task, r.now));
  task.groups[0].place_slot_count = kMaxPlaceSlots;
  EXPECT_TRUE(r.ctl.start(task, r.now));
}

}  // namespace
}  // namespace grasp::control::fsm_test
