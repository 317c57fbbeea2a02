// The task FSM transition table, driven tick by tick with an injected clock.
#include <cmath>
#include <functional>
#include <limits>

#include <gtest/gtest.h>

#include "grasp/control/config.hpp"
#include "grasp/control/task_controller.hpp"

namespace grasp::control {

// Readable failures: "SEARCH" instead of "1-byte object <01>".
void PrintTo(TaskState s, std::ostream* os) { *os << to_string(s); }

namespace {

constexpr std::int64_t kTickUs = 10'000;     // 100 Hz test loop
constexpr std::int64_t kLatencyUs = 5'000;   // capture -> detections

ControlConfig test_config() {
  ControlConfig c;
  c.controller = ControllerConfig{0.05, 0.0, 1.0, 10.0, 10.0, 1, 1};
  c.fsm.stale_after_us = 100'000;
  c.fsm.hold_timeout_us = 500'000;
  c.fsm.terminate_missed_frames = 5;
  c.fsm.lost_frames = 2;
  c.fsm.align_frames = 2;
  c.fsm.tau_close = 0.2;
  c.fsm.tau_similarity = 0.8;
  c.fsm.grasp_us = 300'000;  // longer than the claw's 20 ticks to close
  c.fsm.release_us = 100'000;
  c.fsm.settle_us = 40'000;
  c.fsm.search_period_us = 1'000'000;
  return c;
}

Observation small(std::uint8_t group = 0, double cx = 0.5, double cy = 0.5, double logit = 0.9) {
  return Observation{group, Box{cx, cy, 0.1, 0.1}, logit};
}
Observation big(std::uint8_t group = 0) { return Observation{group, Box{0.5, 0.5, 0.5, 0.5}, 0.9}; }

Task make_task(std::uint32_t groups, std::uint16_t max_objects = 1) {
  Task t;
  t.group_count = groups;
  for (std::uint32_t g = 0; g < groups; ++g) {
    t.groups[g].place_target = GantryTarget{0.32 + 0.02 * g, 0.2, 0.2};
    t.groups[g].max_objects = max_objects;
  }
  return t;
}

class Rig {
 public:
  explicit Rig(const ControlConfig& cfg = test_config()) : cfg(cfg), ctl(cfg) { in.link_up = true; }

  // One tick with a fresh frame holding `obs`.
  TickOutput tick(std::initializer_list<Observation> obs = {}) {
    now += kTickUs;
    in.now_us = now;
    in.detections.clear();
    in.detections.capture_us = now - kLatencyUs;
    for (const auto& o : obs) in.detections.push(o);
    return last = ctl.step(in);
  }
  // One tick with the previous frame (no new detections).
  TickOutput tick_same() {
    now += kTickUs;
    in.now_us = now;
    return last = ctl.step(in);
  }
  TickOutput tick_at(std::int64_t t_us) {
    now = t_us;
    in.now_us = now;
    return last = ctl.step(in);
  }
  // Tick with fresh empty frames until `s` (true) or `max` ticks (false).
  bool run_until(TaskState s, int max = 2000, std::function<TickOutput(Rig&)> f = nullptr) {
    for (int i = 0; i < max; ++i) {
      const TickOutput o = f ? f(*this) : tick();
      if (o.state == s) return true;
    }
    return false;
  }
  void start(const Task& t = make_task(1)) { ASSERT_TRUE(ctl.start(t, now)); }

  // Walks the nominal path up to `s`.
  void drive_to(TaskState s, const Task& t = make_task(1)) {
    tick();
    if (s == TaskState::kIdle) return;
    start(t);
    if (s == TaskState::kSearch) { tick(); return; }
    tick({small()});  // SEARCH -> ALIGN, first in-deadband frame
    if (s == TaskState::kAlign) return;
    tick({small()});  // second in-deadband frame -> APPROACH
    if (s == TaskState::kApproach) return;
    tick({big()});
    if (s == TaskState::kGrasp) return;
    ASSERT_TRUE(run_until(s));
  }

  ControlConfig cfg;
  TaskController ctl;
  TickInput in;
  TickOutput last;
  std::int64_t now = 1'000'000;
};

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

TEST(TaskFsm, SearchSweepsYawWithinScanRangeWhileNothingSeen) {
  ControlConfig cfg = test_config();
  cfg.fsm.terminate_missed_frames = 100000;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i < 200; ++i) {  // two scan periods
    const TickOutput o = r.tick();
    ASSERT_EQ(o.state, TaskState::kSearch);
    lo = std::min(lo, o.joints[idx(Joint::kYaw)]);
    hi = std::max(hi, o.joints[idx(Joint::kYaw)]);
  }
  EXPECT_GE(lo, cfg.fsm.search_yaw_min_deg);
  EXPECT_LE(hi, cfg.fsm.search_yaw_max_deg);
  EXPECT_GT(hi - lo, 60.0);  // it really sweeps, not just sits
  EXPECT_NEAR(r.last.joints[idx(Joint::kPitch)], cfg.fsm.search_pitch_deg, 1e-9);
}

TEST(TaskFsm, SearchToAlignWhenTargetSeenAndStepsOnThatFrame) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  const TickOutput o = r.tick({small(0, 0.8, 0.5)});
  EXPECT_EQ(o.state, TaskState::kAlign);
  EXPECT_TRUE(o.has_target);
  EXPECT_NEAR(o.increment.d_yaw_deg, 10.0 * 0.3, 1e-9);  // α = 0: k · e
}

TEST(TaskFsm, SearchTerminatesAfterNMissedFrames) {
  Rig r;
  r.drive_to(TaskState::kSearch);  // one empty frame already
  for (int i = 2; i < r.cfg.fsm.terminate_missed_frames; ++i) EXPECT_EQ(r.tick().state, TaskState::kSearch);
  // Frames without new detections do not count.
  for (int i = 0; i < 5; ++i) EXPECT_EQ(r.tick_same().state, TaskState::kSearch);
  const TickOutput o = r.tick();
  EXPECT_EQ(o.state, TaskState::kDone);
  EXPECT_TRUE(o.has(kFlagTerminatedByMissedFrames));
  EXPECT_EQ(o.missed_frames, static_cast<std::uint32_t>(r.cfg.fsm.terminate_missed_frames));
}

TEST(TaskFsm, SeenObjectResetsMissedFrameCount) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  r.tick();
  r.tick();
  EXPECT_EQ(r.last.missed_frames, 3u);
  r.tick({small(0, 0.9, 0.5)});
  EXPECT_EQ(r.last.missed_frames, 0u);
}

TEST(TaskFsm, InvalidObservationsAreIgnoredAndFlagged) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TickOutput o = r.tick({Observation{0, Box{nan, 0.5, 0.1, 0.1}, 0.9}, Observation{0, Box{0.5, 0.5, 1e300, 0.1}, 0.9},
                               small(7)});  // group 7 is not in a 1-group task
  EXPECT_EQ(o.state, TaskState::kSearch);
  EXPECT_TRUE(o.has(kFlagRejectedObservation));
  EXPECT_EQ(o.missed_frames, 2u);
}

TEST(TaskFsm, RepeatedFrameIsProcessedOnce) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  const TickOutput first = r.tick({small(0, 0.8, 0.5)});
  ASSERT_EQ(first.state, TaskState::kAlign);
  EXPECT_TRUE(first.has(kFlagNewFrame));
  for (int i = 0; i < 5; ++i) {
    const TickOutput o = r.tick_same();
    EXPECT_FALSE(o.has(kFlagNewFrame));
    EXPECT_EQ(o.increment.d_yaw_deg, 0.0);
  }
  // The single 3° step has been reached and not repeated.
  EXPECT_NEAR(r.last.joints[idx(Joint::kYaw)] - first.joints[idx(Joint::kYaw)], 0.0, 3.0 + 1e-9);
}

TEST(TaskFsm, AlignStaysWhileOffCentreAndAdvancesAfterAlignFrames) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  EXPECT_EQ(r.tick({small(0, 0.7, 0.5)}).state, TaskState::kAlign);
  EXPECT_EQ(r.tick({small(0, 0.6, 0.5)}).state, TaskState::kAlign);
  EXPECT_EQ(r.tick({small(0, 0.52, 0.5)}).state, TaskState::kAlign);  // 1 in deadband
  EXPECT_EQ(r.tick({small(0, 0.9, 0.5)}).state, TaskState::kAlign);   // streak broken
  EXPECT_EQ(r.tick({small(0, 0.51, 0.49)}).state, TaskState::kAlign);
  EXPECT_EQ(r.tick({small(0, 0.49, 0.51)}).state, TaskState::kApproach);
}

TEST(TaskFsm, AlignBackToSearchAfterLostFrames) {
  Rig r;
  r.drive_to(TaskState::kAlign);
  EXPECT_EQ(r.tick().state, TaskState::kAlign);
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

TEST(TaskFsm, ApproachAdvancesAlongApproachAxisWhileCorrecting) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  const double z0 = r.last.joints[idx(Joint::kGantryZ)];
  for (int k = 1; k <= 3; ++k) {
    const TickOutput o = r.tick({small(0, 0.7, 0.5)});
    ASSERT_EQ(o.state, TaskState::kApproach);
    EXPECT_NEAR(o.increment.d_yaw_deg, 2.0, 1e-9);  // still correcting
    for (int i = 0; i < 5; ++i) r.tick_same();       // let the slew limiter catch up
    EXPECT_NEAR(r.last.joints[idx(Joint::kGantryZ)], z0 + k * r.cfg.fsm.approach_step_per_frame, 1e-9);
  }
}

TEST(TaskFsm, ApproachToGraspWhenClose) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  EXPECT_EQ(r.tick({Observation{0, Box{0.5, 0.5, 0.44, 0.44}, 0.9}}).state, TaskState::kApproach);  // A = 0.1936
  const TickOutput o = r.tick({Observation{0, Box{0.5, 0.5, 0.4, 0.5}, 0.9}});                      // A = 0.2
  EXPECT_EQ(o.state, TaskState::kGrasp);
  EXPECT_TRUE(o.has(kFlagClose));
}

TEST(TaskFsm, ApproachExhaustedGraspsAtAxisLimit) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  const bool grasped = r.run_until(TaskState::kGrasp, 5000, [](Rig& rig) { return rig.tick({small()}); });
  ASSERT_TRUE(grasped);
  EXPECT_TRUE(r.last.has(kFlagApproachExhausted));
  EXPECT_NEAR(r.last.joints[idx(Joint::kGantryZ)], r.ctl.arm().limits(Joint::kGantryZ).min, 1e-9);
}

TEST(TaskFsm, ApproachBackToSearchAfterLostFrames) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  EXPECT_EQ(r.tick().state, TaskState::kApproach);
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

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
  for (int i = 1; i < r.cfg.fsm.terminate_missed_frames; ++i) EXPECT_EQ(r.tick().state, TaskState::kSearch);
  EXPECT_EQ(r.tick().state, TaskState::kDone);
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
                         ::testing::Values(TaskState::kIdle, TaskState::kSearch, TaskState::kAlign, TaskState::kApproach,
                                           TaskState::kGrasp, TaskState::kLift, TaskState::kPlace, TaskState::kRelease,
                                           TaskState::kDone, TaskState::kHold),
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

TEST(TaskFsm, OpenLoopAdjustsOnceThenApproachesWithoutCorrection) {
  ControlConfig cfg = test_config();
  cfg.fsm.open_loop = true;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const TickOutput o = r.tick({small(0, 0.8, 0.3)});
  EXPECT_EQ(o.state, TaskState::kApproach);
  EXPECT_NEAR(o.increment.d_yaw_deg, 3.0, 1e-9);
  EXPECT_NEAR(o.increment.d_pitch_deg, -2.0, 1e-9);
  for (int i = 0; i < 5; ++i) r.tick_same();
  const double yaw = r.last.joints[idx(Joint::kYaw)];
  const double pitch = r.last.joints[idx(Joint::kPitch)];
  for (int i = 0; i < 5; ++i) {
    const TickOutput a = r.tick({small(0, 0.9, 0.1)});
    EXPECT_EQ(a.state, TaskState::kApproach);
    EXPECT_EQ(a.increment.d_yaw_deg, 0.0);
  }
  EXPECT_EQ(r.last.joints[idx(Joint::kYaw)], yaw);
  EXPECT_EQ(r.last.joints[idx(Joint::kPitch)], pitch);
  EXPECT_EQ(r.tick({big()}).state, TaskState::kGrasp);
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
}  // namespace grasp::control
