// The task FSM transition table, driven tick by tick with an injected clock: start, stop, DONE,
// HOLD, FAULT and the similarity rule. The states' own behaviour is in fsm_seek_test.cpp (SEARCH,
// ALIGN, APPROACH), fsm_carry_test.cpp (GRASP, LIFT, PLACE, RELEASE) and fsm_stations_test.cpp
// (search stations, object memory).
#include "fsm_rig.hpp"

namespace grasp::control::fsm_test {
namespace {

TEST(TaskFsm, StartsIdleAndHoldsHomePose) {
  Rig r;
  for (int i = 0; i < 5; ++i) {
    const TickOutput o = r.tick({small(0, 0.9, 0.9)});
    EXPECT_EQ(o.state, TaskState::kIdle);
    EXPECT_TRUE(o.joints.isApprox(r.ctl.arm().home_pose()));
  }
}

TEST(TaskFsm, FirstTickStartsFromServoFeedback) {
  Rig r;
  JointVector fb = r.ctl.arm().home_pose();
  fb[idx(Joint::kYaw)] = 33.0;
  r.in.has_feedback = true;
  r.in.feedback = fb;
  EXPECT_EQ(r.tick().joints[idx(Joint::kYaw)], 33.0);
  r.in.feedback[idx(Joint::kYaw)] = -50.0;  // only the first tick seeds
  EXPECT_EQ(r.tick().joints[idx(Joint::kYaw)], 33.0);
}

TEST(TaskFsm, StartEntersSearch) {
  Rig r;
  r.tick();
  r.start();
  EXPECT_EQ(r.ctl.state(), TaskState::kSearch);
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

TEST(TaskFsm, StartRefusedForEmptyOversizedOrNonFiniteTask) {
  Rig r;
  EXPECT_FALSE(r.ctl.start(make_task(0), r.now));
  Task t = make_task(1);
  t.group_count = kMaxGroups + 1;
  EXPECT_FALSE(r.ctl.start(t, r.now));
  t = make_task(2);
  t.groups[1].place_target.y_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(r.ctl.start(t, r.now));
  EXPECT_EQ(r.ctl.state(), TaskState::kIdle);
}

TEST(TaskFsm, NoFrameYetHoldsImmediately) {
  Rig r;
  r.start();
  r.now += kTickUs;
  const TickOutput o = r.tick_at(r.now);  // detections.capture_us is still -1
  EXPECT_EQ(o.state, TaskState::kHold);
  EXPECT_EQ(o.resume_state, TaskState::kSearch);
  EXPECT_TRUE(o.has(kFlagStale));
}

TEST(TaskFsm, TerminatesWhenSimilarityReachesTau) {
  Rig r;
  r.drive_to(TaskState::kAlign);
  r.in.has_similarity = true;
  r.in.similarity_us = r.now;
  r.in.similarity = 0.79;
  EXPECT_EQ(r.tick({small(0, 0.8)}).state, TaskState::kAlign);
  r.in.similarity = 0.8;
  const TickOutput o = r.tick({small(0, 0.8)});
  EXPECT_EQ(o.state, TaskState::kDone);
  EXPECT_TRUE(o.has(kFlagTerminatedBySimilarity));
}

TEST(TaskFsm, SimilarityFromBeforeStartOrNonFiniteIsIgnored) {
  Rig r;
  r.in.has_similarity = true;
  r.in.similarity = 1.0;
  r.in.similarity_us = r.now - 1;  // measured before the task starts
  r.drive_to(TaskState::kSearch);
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
  r.in.similarity_us = r.now;
  r.in.similarity = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

TEST(TaskFsm, SimilarityDoesNotInterruptCarrying) {
  Rig r;
  r.drive_to(TaskState::kLift);
  r.in.has_similarity = true;
  r.in.similarity = 1.0;
  r.in.similarity_us = r.now;
  EXPECT_EQ(r.tick().state, TaskState::kLift);
  ASSERT_TRUE(r.run_until(TaskState::kPlace));
}

TEST(TaskFsm, HoldWithinOneTickAfterStaleAfter) {
  Rig r;
  r.drive_to(TaskState::kAlign);
  const std::int64_t captured = r.in.detections.capture_us;
  // Age == stale_after is still fresh; one microsecond later is stale, in that tick.
  EXPECT_EQ(r.tick_at(captured + r.cfg.fsm.stale_after_us).state, TaskState::kAlign);
  const TickOutput o = r.tick_at(captured + r.cfg.fsm.stale_after_us + 1);
  EXPECT_EQ(o.state, TaskState::kHold);
  EXPECT_EQ(o.resume_state, TaskState::kAlign);
  EXPECT_TRUE(o.has(kFlagStale));
}

TEST(TaskFsm, HoldOnLinkDownInSameTickAndFreezesPose) {
  Rig r;
  r.drive_to(TaskState::kPlace);
  r.tick();
  r.in.link_up = false;
  const TickOutput o = r.tick();
  EXPECT_EQ(o.state, TaskState::kHold);
  EXPECT_EQ(o.resume_state, TaskState::kPlace);
  EXPECT_TRUE(o.has(kFlagLinkDown));
  for (int i = 0; i < 20; ++i) {
    const TickOutput h = r.tick();
    EXPECT_EQ(h.state, TaskState::kHold);
    EXPECT_TRUE(h.joints.isApprox(o.joints)) << "tick " << i;
  }
}

TEST(TaskFsm, HoldTimeoutMovesToSafePoseKeepingClaw) {
  Rig r;
  r.drive_to(TaskState::kLift);
  r.in.link_up = false;
  const TickOutput entered = r.tick();
  ASSERT_EQ(entered.state, TaskState::kHold);
  const std::int64_t t0 = r.now;
  const double claw = entered.joints[idx(Joint::kClaw)];
  while (r.now + kTickUs - t0 < r.cfg.fsm.hold_timeout_us) EXPECT_FALSE(r.tick().has(kFlagSafePose));
  EXPECT_TRUE(r.tick().has(kFlagSafePose));
  for (int i = 0; i < 500; ++i) r.tick();
  JointVector safe = r.ctl.arm().safe_pose();
  safe[idx(Joint::kClaw)] = claw;
  EXPECT_TRUE(r.last.joints.isApprox(safe, 1e-9));
  EXPECT_EQ(r.last.state, TaskState::kHold);
}

TEST(TaskFsm, HoldResumesPreviousStateWhenFreshDataReturns) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  r.in.link_up = false;
  EXPECT_EQ(r.tick({small()}).state, TaskState::kHold);
  r.in.link_up = true;
  EXPECT_EQ(r.tick({small()}).state, TaskState::kApproach);
}

TEST(TaskFsm, HoldAfterSafePoseResumesAlignAsSearch) {
  Rig r;
  r.drive_to(TaskState::kAlign);
  ASSERT_TRUE(r.run_until(TaskState::kHold, 100, [](Rig& rig) { return rig.tick_same(); }));
  for (int i = 0; i < 60; ++i) r.tick_same();  // past hold_timeout
  ASSERT_TRUE(r.last.has(kFlagSafePose));
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

TEST(TaskFsm, HoldAfterSafePoseResumesCarryingState) {
  Rig r;
  r.drive_to(TaskState::kPlace);
  r.in.link_up = false;
  for (int i = 0; i < 60; ++i) r.tick();  // past hold_timeout
  ASSERT_TRUE(r.last.has(kFlagSafePose));
  r.in.link_up = true;
  EXPECT_EQ(r.tick().state, TaskState::kPlace);
  ASSERT_TRUE(r.run_until(TaskState::kRelease));
}

TEST(TaskFsm, FutureCaptureTimeCountsAsStale) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  r.now += kTickUs;
  r.in.detections.capture_us = r.now + 1;
  const TickOutput o = r.tick_at(r.now);
  EXPECT_EQ(o.state, TaskState::kHold);
  EXPECT_TRUE(o.has(kFlagStale));
}

class FaultFromState : public ::testing::TestWithParam<TaskState> {};

TEST_P(FaultFromState, GoesToSafePoseKeepingClaw) {
  Rig r;
  if (GetParam() == TaskState::kHold) {
    r.drive_to(TaskState::kApproach);
    r.in.link_up = false;
    ASSERT_EQ(r.tick().state, TaskState::kHold);
  } else if (GetParam() == TaskState::kDone) {
    r.drive_to(TaskState::kSearch);
    ASSERT_TRUE(r.run_until(TaskState::kDone));
  } else {
    r.drive_to(GetParam());
  }
  ASSERT_EQ(r.last.state, GetParam());
  r.in.fault = FaultCode::kServo;
  const TickOutput o = r.tick();
  EXPECT_EQ(o.state, TaskState::kFault);
  EXPECT_EQ(o.fault, FaultCode::kServo);
  EXPECT_TRUE(o.has(kFlagSafePose));
  const double claw = o.joints[idx(Joint::kClaw)];
  for (int i = 0; i < 500; ++i) ASSERT_EQ(r.tick().state, TaskState::kFault);
  JointVector safe = r.ctl.arm().safe_pose();
  safe[idx(Joint::kClaw)] = claw;
  EXPECT_TRUE(r.last.joints.isApprox(safe, 1e-9));
}

INSTANTIATE_TEST_SUITE_P(AllStates, FaultFromState,
                         ::testing::Values(TaskState::kIdle, TaskState::kSearch, TaskState::kAlign,
                                           TaskState::kApproach, TaskState::kGrasp, TaskState::kLift, TaskState::kPlace,
                                           TaskState::kRelease, TaskState::kDone, TaskState::kHold),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(TaskFsm, FaultCanOpenClawWhenConfigured) {
  ControlConfig cfg = test_config();
  cfg.fsm.safe_pose_keeps_claw = false;
  Rig r(cfg);
  r.drive_to(TaskState::kLift);
  r.in.fault = FaultCode::kEmergencyStop;
  for (int i = 0; i < 500; ++i) r.tick();
  EXPECT_TRUE(r.last.joints.isApprox(r.ctl.arm().safe_pose(), 1e-9));
}

TEST(TaskFsm, ClearFaultRefusedWhileAssertedThenIdle) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  r.in.fault = FaultCode::kCamera;
  r.tick();
  EXPECT_FALSE(r.ctl.start(make_task(1), r.now));
  r.ctl.stop();  // stop does not bypass the latch
  EXPECT_EQ(r.ctl.state(), TaskState::kFault);
  EXPECT_FALSE(r.ctl.clear_fault());
  r.in.fault = FaultCode::kNone;
  EXPECT_EQ(r.tick().state, TaskState::kFault);  // FAULT latches
  EXPECT_TRUE(r.ctl.clear_fault());
  const TickOutput o = r.tick();
  EXPECT_EQ(o.state, TaskState::kIdle);
  EXPECT_EQ(o.fault, FaultCode::kNone);
  EXPECT_TRUE(r.ctl.start(make_task(1), r.now));
}

TEST(TaskFsm, StopReturnsToIdleAndHome) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  r.ctl.stop();
  for (int i = 0; i < 500; ++i) ASSERT_EQ(r.tick({small()}).state, TaskState::kIdle);
  EXPECT_TRUE(r.last.joints.isApprox(r.ctl.arm().home_pose(), 1e-9));
}

TEST(TaskFsm, DoneReturnsHomeAndAcceptsNewTask) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  ASSERT_TRUE(r.run_until(TaskState::kDone));
  for (int i = 0; i < 500; ++i) r.tick();
  EXPECT_TRUE(r.last.joints.isApprox(r.ctl.arm().home_pose(), 1e-9));
  EXPECT_TRUE(r.ctl.start(make_task(1), r.now));
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

TEST(TaskFsm, StateNamesAreDistinct) {
  for (std::size_t a = 0; a < kNumTaskStates; ++a)
    for (std::size_t b = a + 1; b < kNumTaskStates; ++b)
      EXPECT_NE(to_string(static_cast<TaskState>(a)), to_string(static_cast<TaskState>(b)));
}

}  // namespace
}  // namespace grasp::control::fsm_test
