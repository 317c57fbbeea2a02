// The task FSM's seeking states, tick by tick: SEARCH, ALIGN (centring, latency compensation,
// open loop) and APPROACH (work-surface stop, quarter turn).
#include "fsm_rig.hpp"

namespace grasp::control::fsm_test {
namespace {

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

TEST(TaskFsm, OnlyAnObjectCentredOnResetsMissedFrameCount) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  r.tick();
  r.tick();
  EXPECT_EQ(r.last.missed_frames, 3u);
  EXPECT_EQ(r.tick({small(0, 0.9, 0.5)}).state, TaskState::kAlign);
  EXPECT_EQ(r.last.missed_frames, 3u);  // seen, not yet confirmed
  r.tick({small()});
  EXPECT_EQ(r.tick({small()}).state, TaskState::kApproach);
  EXPECT_EQ(r.last.missed_frames, 0u);
}

TEST(TaskFsm, FlickeringFalsePositivesDoNotKeepTheSearchAlive) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  // Something shows up every third frame and is gone before it can be centred.
  int i = 0;
  for (; i < 2000 && r.last.state != TaskState::kDone; ++i) {
    if (i % 3 == 0) {
      r.tick({small(0, 0.8, 0.3)});
    } else {
      r.tick();
    }
  }
  EXPECT_EQ(r.last.state, TaskState::kDone);
  EXPECT_TRUE(r.last.has(kFlagTerminatedByMissedFrames));
}

TEST(TaskFsm, InvalidObservationsAreIgnoredAndFlagged) {
  Rig r;
  r.drive_to(TaskState::kSearch);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TickOutput o =
      r.tick({Observation{0, Box{nan, 0.5, 0.1, 0.1}, 0.9}, Observation{0, Box{0.5, 0.5, 1e300, 0.1}, 0.9},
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
    for (int i = 0; i < 5; ++i) r.tick_same();      // let the slew limiter catch up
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

// Work-surface stop: pitched 30 deg down, jaws 0.16 m ahead of the pivot, so they are
// 0.08 m below it; a floor at jaw height 0.10 m is gantry z 0.18 m.
ControlConfig floor_config(double step_per_frame) {
  ControlConfig c = test_config();
  c.fsm.search_pitch_deg = 30.0;
  c.fsm.approach_step_per_frame = step_per_frame;
  c.fsm.approach_floor_enabled = true;
  c.fsm.approach_floor_jaw_z_m = 0.10;
  c.fsm.jaw_reach_m = 0.16;
  return c;
}

TEST(TaskFsm, ApproachClosesWhenTheJawsReachTheWorkSurface) {
  Rig r(floor_config(-0.01));
  r.drive_to(TaskState::kApproach);
  // The box stays small (never A >= tau_close): only the surface can end the descent.
  const bool grasped = r.run_until(TaskState::kGrasp, 5000, [](Rig& rig) { return rig.tick({small()}); });
  ASSERT_TRUE(grasped);
  EXPECT_TRUE(r.last.has(kFlagClose));
  EXPECT_FALSE(r.last.has(kFlagApproachExhausted));
  const double jaw_z = r.last.joints[idx(Joint::kGantryZ)] -
                       0.16 * std::sin(r.last.joints[idx(Joint::kPitch)] * 3.14159265358979323846 / 180.0);
  EXPECT_NEAR(jaw_z, 0.10, 1e-6);
}

TEST(TaskFsm, ApproachNeverStepsTheJawsBelowTheWorkSurface) {
  // 0.35 - 0.18 = 0.17 m is not a multiple of 0.03 m: the last step is cut short at the floor.
  Rig r(floor_config(-0.03));
  r.drive_to(TaskState::kApproach);
  double lowest = 1.0;
  const bool grasped = r.run_until(TaskState::kGrasp, 5000, [&lowest](Rig& rig) {
    TickOutput o = rig.tick({small()});
    lowest = std::min(lowest, o.joints[idx(Joint::kGantryZ)]);
    return o;
  });
  ASSERT_TRUE(grasped);
  EXPECT_GE(lowest, 0.18 - 1e-6);
  EXPECT_NEAR(r.last.joints[idx(Joint::kGantryZ)], 0.18, 1e-6);
}

TEST(TaskFsm, ApproachStillClosesOnTheBoxAreaAboveTheWorkSurface) {
  Rig r(floor_config(-0.01));
  r.drive_to(TaskState::kApproach);
  const TickOutput o = r.tick({Observation{0, Box{0.5, 0.5, 0.4, 0.5}, 0.9}});  // A = 0.2 = tau_close
  EXPECT_EQ(o.state, TaskState::kGrasp);
  EXPECT_GT(o.joints[idx(Joint::kGantryZ)], 0.30);  // long before the floor
}

// Quarter turn: pitched 30 deg down, the jaws are 0.16 * cos(30 deg) ahead of the pivot seen from
// above, along (-sin yaw, cos yaw).
ControlConfig turn_config() {
  ControlConfig c = test_config();
  c.fsm.search_pitch_deg = 30.0;
  c.fsm.jaw_reach_m = 0.16;
  c.fsm.orient_aspect = 1.5;
  return c;
}

Eigen::Vector2d jaws_from_above(const TickOutput& o) {
  const double kDeg = 3.14159265358979323846 / 180.0;
  const double r = 0.16 * std::cos(o.joints[idx(Joint::kPitch)] * kDeg);
  const double yaw = o.joints[idx(Joint::kYaw)] * kDeg;
  return {o.joints[idx(Joint::kGantryX)] - r * std::sin(yaw), o.joints[idx(Joint::kGantryY)] + r * std::cos(yaw)};
}

const Observation kWideClose{0, Box{0.5, 0.5, 0.8, 0.3}, 0.9};    // A = 0.24, along the jaws
const Observation kNarrowClose{0, Box{0.5, 0.5, 0.3, 0.8}, 0.9};  // A = 0.24, across them

TEST(TaskFsm, WideCloseBoxTurnsAQuarterAboutTheJawsBeforeClosing) {
  Rig r(turn_config());
  r.drive_to(TaskState::kApproach);
  const double yaw0 = r.last.joints[idx(Joint::kYaw)];
  const Eigen::Vector2d jaws0 = jaws_from_above(r.last);
  const TickOutput o = r.tick({kWideClose});
  EXPECT_EQ(o.state, TaskState::kApproach);  // not GRASP yet
  EXPECT_TRUE(o.has(kFlagQuarterTurn));
  // Frames during the turn are not acted on; once it is done, the next frame closes.
  int ticks = 0;
  while (r.tick({kWideClose}).state == TaskState::kApproach && ticks < 2000) {
    EXPECT_FALSE(r.last.has(kFlagClose));
    ++ticks;
  }
  ASSERT_EQ(r.last.state, TaskState::kGrasp);
  EXPECT_GT(ticks, 30);  // a 90 deg yaw turn at 3 deg per tick
  EXPECT_NEAR(std::fabs(r.last.joints[idx(Joint::kYaw)] - yaw0), 90.0, 1e-6);
  EXPECT_NEAR((jaws_from_above(r.last) - jaws0).norm(), 0.0, 1e-6);  // the jaws stayed over the object
}

TEST(TaskFsm, QuarterTurnHappensOnceThenTheNextFrameCloses) {
  Rig r(turn_config());
  r.drive_to(TaskState::kApproach);
  r.tick({kWideClose});
  bool grasped = false;
  int turns = 0;
  for (int i = 0; i < 2000 && !grasped; ++i) {
    const TickOutput o = r.tick({kWideClose});  // still wide after the turn: close anyway
    turns += o.has(kFlagQuarterTurn) ? 1 : 0;
    grasped = o.state == TaskState::kGrasp;
  }
  EXPECT_TRUE(grasped);
  EXPECT_EQ(turns, 0);
}

TEST(TaskFsm, BoxAcrossTheJawsClosesWithoutTurning) {
  Rig r(turn_config());
  r.drive_to(TaskState::kApproach);
  const TickOutput o = r.tick({kNarrowClose});
  EXPECT_EQ(o.state, TaskState::kGrasp);
  EXPECT_FALSE(o.has(kFlagQuarterTurn));
}

TEST(TaskFsm, QuarterTurnOffByDefault) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  EXPECT_EQ(r.tick({kWideClose}).state, TaskState::kGrasp);
}

TEST(TaskFsm, ApproachBackToSearchAfterLostFrames) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  EXPECT_EQ(r.tick().state, TaskState::kApproach);
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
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

TEST(TaskFsm, SearchToAlignGoesBackToTheYawTheFrameWasCapturedAt) {
  ControlConfig cfg = test_config();
  cfg.fsm.terminate_missed_frames = 100000;
  cfg.fsm.stale_after_us = 1'000'000;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  for (int i = 0; i < 15; ++i) r.tick();  // the scan turns away from mid-range
  const double yaw_then = r.last.joints[idx(Joint::kYaw)];
  const std::int64_t captured = r.now;
  for (int i = 0; i < 10; ++i) r.tick_same();  // no newer frame meanwhile
  ASSERT_GT(std::fabs(r.last.joints[idx(Joint::kYaw)] - yaw_then), 10.0);
  // A box, centred, from a frame captured 100 ms ago: the target was where the camera looked then.
  r.now += kTickUs;
  r.in.now_us = r.now;
  r.in.detections.clear();
  r.in.detections.capture_us = captured;
  r.in.detections.push(small());
  ASSERT_EQ(r.ctl.step(r.in).state, TaskState::kAlign);
  for (int i = 0; i < 20; ++i) r.tick_same();
  EXPECT_NEAR(r.last.joints[idx(Joint::kYaw)], yaw_then, 1e-9);
}

// Two ALIGN frames captured 200 ms apart but answered together: the second one's box
// was measured from the pose at its capture, before the first correction.
double yaw_after_two_late_frames(bool compensate) {
  ControlConfig cfg = test_config();
  cfg.fsm.latency_compensation = compensate;
  cfg.fsm.stale_after_us = 1'000'000;
  cfg.fsm.lost_frames = 100;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  const std::int64_t t_capture = r.now;
  const double yaw_at_capture = r.last.joints[idx(Joint::kYaw)];
  for (int i = 0; i < 20; ++i) r.tick_same();  // the scan moves on meanwhile
  auto late = [&](double cx, std::int64_t capture_us) {
    r.now += kTickUs;
    r.in.now_us = r.now;
    r.in.detections.clear();
    r.in.detections.capture_us = capture_us;
    r.in.detections.push(small(0, cx, 0.5));
    return r.last = r.ctl.step(r.in);
  };
  EXPECT_EQ(late(0.8, t_capture).state, TaskState::kAlign);  // back to the capture yaw, then + k·e
  for (int i = 0; i < 30; ++i) r.tick_same();                // slew back (3°/tick)
  EXPECT_NEAR(r.last.joints[idx(Joint::kYaw)], yaw_at_capture + 10.0 * 0.3, 1e-9);
  // Captured just after the first, before the 3° correction had any effect: still at e = 0.3.
  late(0.8, t_capture + 1);
  for (int i = 0; i < 30; ++i) r.tick_same();
  return r.last.joints[idx(Joint::kYaw)] - yaw_at_capture;
}

TEST(TaskFsm, LatencyCompensationAppliesIncrementsToThePoseAtCapture) {
  // Compensated: the same error measured from the same pose asks for the same pose.
  EXPECT_NEAR(yaw_after_two_late_frames(true), 3.0, 1e-9);
  // The paper's incremental setpoint applies it twice.
  EXPECT_NEAR(yaw_after_two_late_frames(false), 6.0, 1e-9);
}

// --- centring tolerance (separate from the deadband) ---

TEST(TaskFsm, AlignFinishesWithoutDeadbandWithinAlignTolerance) {
  ControlConfig cfg = test_config();
  cfg.controller.deadband = 0.0;  // the paper's "no smoothing, no deadband" ablation
  cfg.fsm.align_tolerance = 0.03;
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  EXPECT_EQ(r.tick({small(0, 0.7, 0.5)}).state, TaskState::kAlign);
  const TickOutput a = r.tick({small(0, 0.52, 0.49)});
  EXPECT_EQ(a.state, TaskState::kAlign);
  EXPECT_NE(a.increment.d_yaw_deg, 0.0);  // no deadband: still correcting the 0.02 error
  EXPECT_EQ(r.tick({small(0, 0.49, 0.515)}).state, TaskState::kApproach);
}

TEST(TaskFsm, AlignToleranceBelowTheErrorKeepsAligning) {
  ControlConfig cfg = test_config();
  cfg.fsm.align_tolerance = 0.01;  // tighter than the 0.05 deadband
  Rig r(cfg);
  r.drive_to(TaskState::kSearch);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(r.tick({small(0, 0.53, 0.5)}).state, TaskState::kAlign);
}

}  // namespace
}  // namespace grasp::control::fsm_test
