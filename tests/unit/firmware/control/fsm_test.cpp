// The task FSM transition table, driven tick by tick with an injected clock.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "grasp/control/config.hpp"
#include "grasp/control/table_point.hpp"
#include "grasp/control/task_controller.hpp"

namespace grasp::control {

// Readable failures: "SEARCH" instead of "1-byte object <01>".
void PrintTo(TaskState s, std::ostream* os) { *os << to_string(s); }

namespace {

constexpr std::int64_t kTickUs = 10'000;    // 100 Hz test loop
constexpr std::int64_t kLatencyUs = 5'000;  // capture -> detections

ControlConfig test_config() {
  ControlConfig c;
  c.controller = ControllerConfig{0.05, 0.0, 1.0, 10.0, 10.0, 1, 1};
  // The FSM is tested on its own here; the lock (and its dropout rule) in selection_test.
  c.selection.lock_enabled = false;
  c.fsm.stale_after_us = 100'000;
  c.fsm.hold_timeout_us = 500'000;
  c.fsm.terminate_missed_frames = 5;
  c.fsm.lost_frames = 2;
  c.fsm.align_frames = 2;
  c.fsm.align_tolerance = 0.05;  // = the deadband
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
  TickOutput tick(std::initializer_list<Observation> obs = {}) { return tick(std::vector<Observation>(obs)); }
  TickOutput tick(const std::vector<Observation>& obs) {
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
  // SEARCH trusts only frames captured after the gantry settled at the station: tick empty
  // frames until it has.
  void settle_search() {
    for (int i = 0; i < 5000; ++i) {
      if (tick().has(kFlagStationReady)) return;
    }
    FAIL() << "the gantry never settled at the search station";
  }

  // Walks the nominal path up to `s`.
  void drive_to(TaskState s, const Task& t = make_task(1)) {
    tick();
    if (s == TaskState::kIdle) return;
    start(t);
    settle_search();
    if (s == TaskState::kSearch) {
      tick();
      return;
    }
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
    const TickOutput o = rig.tick({small()});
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
    const TickOutput o = r.tick();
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
    const TickOutput o = r.tick(obs);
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

TEST(TaskFsm, StateNamesAreDistinct) {
  for (std::size_t a = 0; a < kNumTaskStates; ++a)
    for (std::size_t b = a + 1; b < kNumTaskStates; ++b)
      EXPECT_NE(to_string(static_cast<TaskState>(a)), to_string(static_cast<TaskState>(b)));
}

}  // namespace
}  // namespace grasp::control
