// The task switch: a new task while an object is in the claw first finishes the placement of
// that object at the running task's place target; the new task begins after the release.
#include "fsm_rig.hpp"

namespace grasp::control::fsm_test {
namespace {

constexpr double kTol = 1e-9;

// A task whose single group goes somewhere else than make_task's.
Task other_task(std::uint32_t groups = 1) {
  Task t = make_task(groups);
  for (std::uint32_t g = 0; g < groups; ++g) t.groups[g].place_target = GantryTarget{0.1, 0.5, 0.3};
  return t;
}

bool at(const TickOutput& o, const GantryTarget& p) {
  return std::fabs(o.joints[idx(Joint::kGantryX)] - p.x_m) < kTol &&
         std::fabs(o.joints[idx(Joint::kGantryY)] - p.y_m) < kTol &&
         std::fabs(o.joints[idx(Joint::kGantryZ)] - p.z_m) < kTol;
}

// Ticks until kFlagTaskSwitched; the claw must not begin to open until the arm stands at `place`.
// Returns false when the switch never came or the claw opened elsewhere.
::testing::AssertionResult carried_to_then_switched(Rig& r, const GantryTarget& place) {
  bool opened_at_place = false;
  double claw = r.last.joints[idx(Joint::kClaw)];
  for (int i = 0; i < 5000; ++i) {
    const TickOutput o = r.tick();
    const bool opened = o.joints[idx(Joint::kClaw)] < claw;  // opening (GRASP may still be closing)
    claw = o.joints[idx(Joint::kClaw)];
    if (o.has(kFlagTaskSwitched)) {
      if (o.state != TaskState::kSearch) return ::testing::AssertionFailure() << "switched into " << to_string(o.state);
      return ::testing::AssertionSuccess();
    }
    if (opened && !opened_at_place && at(o, place)) opened_at_place = true;
    if (opened && !opened_at_place) {
      return ::testing::AssertionFailure()
             << "claw opened in " << to_string(o.state) << " at gantry (" << o.joints[idx(Joint::kGantryX)] << ", "
             << o.joints[idx(Joint::kGantryY)] << ", " << o.joints[idx(Joint::kGantryZ)] << ")";
    }
  }
  return ::testing::AssertionFailure() << "the new task never began";
}

TEST(TaskSwitch, NewTaskWhileLiftingPlacesTheObjectAtTheOldTargetFirst) {
  Rig r;
  const Task old_task = make_task(1);
  r.drive_to(TaskState::kLift, old_task);
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  EXPECT_TRUE(r.ctl.switch_pending());
  EXPECT_EQ(r.tick().state, TaskState::kLift);  // not SEARCH: that would open the claw here
  EXPECT_TRUE(carried_to_then_switched(r, old_task.groups[0].place_target));
  EXPECT_FALSE(r.ctl.switch_pending());
  EXPECT_EQ(r.last.placed_total, 0u);  // the new task's count
  EXPECT_EQ(r.last.joints[idx(Joint::kClaw)], 0.0);
}

TEST(TaskSwitch, NewTaskWhileTravellingToThePlaceKeepsTheClawShut) {
  Rig r;
  const Task old_task = make_task(1);
  r.drive_to(TaskState::kPlace, old_task);
  r.tick();
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  EXPECT_TRUE(carried_to_then_switched(r, old_task.groups[0].place_target));
}

TEST(TaskSwitch, NewTaskWhileClosingOnAnObjectWaitsForItsRelease) {
  Rig r;
  const Task old_task = make_task(1);
  r.drive_to(TaskState::kGrasp, old_task);
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  EXPECT_EQ(r.tick().state, TaskState::kGrasp);
  EXPECT_TRUE(carried_to_then_switched(r, old_task.groups[0].place_target));
}

TEST(TaskSwitch, NewTaskWhileSeekingSwitchesAtOnce) {
  Rig r;
  r.drive_to(TaskState::kApproach);
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  EXPECT_FALSE(r.ctl.switch_pending());
  EXPECT_EQ(r.tick().state, TaskState::kSearch);
}

TEST(TaskSwitch, TheNewTaskRunsAfterTheSwitch) {
  Rig r;
  r.drive_to(TaskState::kLift, make_task(1));
  const Task next = other_task(2);
  ASSERT_TRUE(r.ctl.start(next, r.now));
  ASSERT_TRUE(carried_to_then_switched(r, make_task(1).groups[0].place_target));
  r.settle_search();
  // Group 1 exists only in the new task; its object is delivered to the new task's target.
  EXPECT_EQ(r.tick({small(1)}).state, TaskState::kAlign);
  r.tick({small(1)});
  r.tick({big(1)});
  ASSERT_TRUE(r.run_until(TaskState::kRelease));
  EXPECT_TRUE(at(r.last, next.groups[1].place_target));
}

TEST(TaskSwitch, ALaterTaskReplacesTheWaitingOne) {
  Rig r;
  r.drive_to(TaskState::kLift, make_task(1));
  ASSERT_TRUE(r.ctl.start(other_task(1), r.now));
  ASSERT_TRUE(r.ctl.start(other_task(2), r.now));
  ASSERT_TRUE(carried_to_then_switched(r, make_task(1).groups[0].place_target));
  r.settle_search();
  EXPECT_EQ(r.tick({small(1)}).state, TaskState::kAlign);  // group 1: the later task's
}

TEST(TaskSwitch, AnInvalidTaskWhileCarryingIsRefusedAndChangesNothing) {
  Rig r;
  r.drive_to(TaskState::kLift, make_task(1));
  EXPECT_FALSE(r.ctl.start(make_task(0), r.now));
  EXPECT_FALSE(r.ctl.switch_pending());
  ASSERT_TRUE(r.run_until(TaskState::kDone));
  EXPECT_EQ(r.last.placed_total, 1u);
}

TEST(TaskSwitch, AFaultDropsTheWaitingTask) {
  Rig r;
  r.drive_to(TaskState::kLift, make_task(1));
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  r.in.fault = FaultCode::kServo;
  EXPECT_EQ(r.tick().state, TaskState::kFault);
  EXPECT_FALSE(r.ctl.switch_pending());
  r.in.fault = FaultCode::kNone;
  r.tick();
  ASSERT_TRUE(r.ctl.clear_fault());
  for (int i = 0; i < 100; ++i) ASSERT_EQ(r.tick().state, TaskState::kIdle);
}

TEST(TaskSwitch, HoldWhileCarryingKeepsTheSwitchWaiting) {
  Rig r;
  const Task old_task = make_task(1);
  r.drive_to(TaskState::kPlace, old_task);
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  r.in.link_up = false;
  EXPECT_EQ(r.tick().state, TaskState::kHold);
  ASSERT_TRUE(r.ctl.start(other_task(2), r.now));  // the host resends on reconnect
  EXPECT_TRUE(r.ctl.switch_pending());
  r.in.link_up = true;
  EXPECT_EQ(r.tick().state, TaskState::kPlace);
  EXPECT_TRUE(carried_to_then_switched(r, old_task.groups[0].place_target));
}

ControlConfig verify_config() {
  ControlConfig c = test_config();
  c.fsm.verify_frames = 2;
  c.fsm.verify_radius = 0.15;
  c.fsm.verify_area_ratio = 0.5;
  return c;
}

TEST(TaskSwitch, TheCameraCheckAfterLiftIsSkippedWhileASwitchWaits) {
  // The detections now answer the new task's queries: a box of "group 0" far from the claw is
  // another object, and must not open the claw up at lift height as a "missed grasp".
  Rig r(verify_config());
  const Task old_task = make_task(1);
  r.drive_to(TaskState::kLift, old_task);
  ASSERT_TRUE(r.ctl.start(other_task(), r.now));
  for (int i = 0; i < 2000 && r.last.state == TaskState::kLift; ++i) {
    r.tick({small(0, 0.5, 0.6)});
    ASSERT_FALSE(r.last.has(kFlagGraspMissed));
  }
  EXPECT_EQ(r.last.state, TaskState::kPlace);
  EXPECT_TRUE(carried_to_then_switched(r, old_task.groups[0].place_target));
}

}  // namespace
}  // namespace grasp::control::fsm_test
