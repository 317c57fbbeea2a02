#include <gtest/gtest.h>

#include <cmath>

#include "grasp/sim/grasp_model.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {
namespace {

constexpr double kPitch = 60.0;

Pose resting(double x, double y, double yaw_deg = 0.0) {
  Pose p;
  p.R = rot_z(deg_to_rad(yaw_deg));
  p.t = {x, y, 0.0};
  return p;
}

const ObjectSpec& spec(std::string_view name) { return catalogue()[*find_object(name)]; }

Eigen::Vector3d centre_of(const ObjectSpec& s, const Pose& p) { return p.apply(s.centre_m()); }

TEST(CaptureRegion, AlignedObjectIsCaptured) {
  const ArmGeometry g;
  const ObjectSpec& block = spec("brown block");
  const Pose obj = resting(0.3, 0.2);
  const Pose claw = claw_pose(g, pose_for_claw(g, centre_of(block, obj), 0.0, kPitch, 0.0, 0.0));
  const CaptureCheck c = check_capture(g, claw, block, obj, g.max_opening_m);
  EXPECT_TRUE(c.captured()) << to_string(c.result);
  EXPECT_NEAR(c.width_m, 0.045, 1e-9);  // a cube square to the jaws
  EXPECT_LT(c.offset_m.norm(), 1e-9);
}

TEST(CaptureRegion, LateralMisalignmentBeyondTheOpenJawsIsRejected) {
  const ArmGeometry g;
  const ObjectSpec& block = spec("brown block");
  const Pose obj = resting(0.3, 0.2);
  // Open gap 9 cm, block 4.5 cm: it fits while |dx| + 2.25 cm <= 4.5 cm + tolerance.
  const double limit = 0.5 * g.max_opening_m - 0.5 * 0.045 + g.lateral_tolerance_m;
  for (double dx : {limit - 0.002, limit + 0.002}) {
    const Eigen::Vector3d jaw = centre_of(block, obj) + Eigen::Vector3d(dx, 0, 0);
    const Pose claw = claw_pose(g, pose_for_claw(g, jaw, 0.0, kPitch, 0.0, 0.0));
    const CaptureCheck c = check_capture(g, claw, block, obj, g.max_opening_m);
    EXPECT_EQ(c.captured(), dx < limit) << "dx=" << dx << " " << to_string(c.result);
    if (dx > limit) {
      EXPECT_EQ(c.result, CaptureResult::kLateral);
    }
  }
}

TEST(CaptureRegion, ObjectShortOfOrPastTheJawsIsRejected) {
  const ArmGeometry g;
  const ObjectSpec& block = spec("brown block");
  const Pose obj = resting(0.3, 0.2);
  const Pose aligned = claw_pose(g, pose_for_claw(g, centre_of(block, obj), 0.0, kPitch, 0.0, 0.0));
  // Pull the claw back 6 cm along its approach axis: the object is ahead of the jaw tips.
  Pose back = aligned;
  back.t -= 0.06 * aligned.R.col(1);
  EXPECT_EQ(check_capture(g, back, block, obj, g.max_opening_m).result, CaptureResult::kApproach);
}

TEST(CaptureRegion, TooLargeObjectIsRejectedAndRotationMatters) {
  const ArmGeometry g;
  const ObjectSpec& box = spec("cardboard box");  // 12 x 10 cm footprint > 9 cm opening
  const Pose obj = resting(0.3, 0.2);
  const Pose claw = claw_pose(g, pose_for_claw(g, centre_of(box, obj), 0.0, kPitch, 0.0, 0.0));
  EXPECT_EQ(check_capture(g, claw, box, obj, g.max_opening_m).result, CaptureResult::kTooLarge);
  // A 9 cm prism fits square to the jaws only if turned along the approach.
  const ObjectSpec& prism = spec("brown rectangular prism");
  const Pose across = resting(0.3, 0.2, 0.0), along = resting(0.3, 0.2, 90.0);
  const Pose c2 = claw_pose(g, pose_for_claw(g, centre_of(prism, across), 0.0, kPitch, 0.0, 0.0));
  EXPECT_EQ(check_capture(g, c2, prism, across, 0.08).result, CaptureResult::kTooLarge);
  EXPECT_TRUE(check_capture(g, c2, prism, along, 0.08).captured());
}

TEST(CaptureRegion, RoundObjectIsItsDiameterWideWhicheverWayItIsTurned) {
  const ArmGeometry g;
  const ObjectSpec& tape = spec("yellow tape");  // upright roll, 7.5 cm diameter
  for (double yaw_deg : {0.0, 30.0, 45.0, 90.0}) {
    const Pose obj = resting(0.3, 0.2, yaw_deg);
    const Pose claw = claw_pose(g, pose_for_claw(g, centre_of(tape, obj), 0.0, kPitch, 0.0, 0.0));
    const CaptureCheck c = check_capture(g, claw, tape, obj, g.max_opening_m);
    EXPECT_NEAR(c.width_m, 0.075, 1e-9) << "yaw " << yaw_deg;
    EXPECT_TRUE(c.captured()) << "yaw " << yaw_deg << ": " << to_string(c.result);
  }
}

TEST(ObjectShape, BoxWidthGrowsWhenTurnedButACylinderDoesNot) {
  const ObjectSpec& block = spec("brown block");  // 4.5 cm cube
  const ObjectSpec& tape = spec("yellow tape");
  const Eigen::Vector3d diagonal = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  EXPECT_NEAR(block.width_along_m(Eigen::Vector3d::UnitX()), 0.045, 1e-12);
  EXPECT_NEAR(block.width_along_m(diagonal), 0.045 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(tape.width_along_m(diagonal), tape.width_along_m(Eigen::Vector3d::UnitX()), 1e-12);
  EXPECT_NEAR(tape.width_along_m(Eigen::Vector3d::UnitZ()), tape.extents_m().z(), 1e-12);  // its height
}

// --- the grasp in the world: close, lift, place ---

struct Rig {
  World world;
  static Rig make(std::string_view object, double x = 0.30, double y = 0.20, double yaw = 0.0) {
    WorldConfig cfg;
    cfg.effector = {64, 48, 62.2};
    cfg.shelf_camera = {160, 120, 58.0};
    Scenario sc;
    sc.objects = {{std::string(object), x, y, yaw}};
    auto w = World::create(cfg, sc);
    EXPECT_TRUE(w.ok());
    return Rig{std::move(*w)};
  }
  void go(const JointState& q, double seconds) {
    world.arm().command_joints(q);
    for (int i = 0; i < static_cast<int>(seconds / 0.02); ++i) world.step(20'000);
  }
  JointState at_object(double lateral_m = 0.0, double claw = 0.0) {
    const ObjectState& o = world.objects()[0];
    const Eigen::Vector3d c = o.pose.apply(o.spec->centre_m()) + Eigen::Vector3d(lateral_m, 0, 0);
    return pose_for_claw(world.config().arm.geometry, c, 0.0, kPitch, 0.0, claw);
  }
};

TEST(Grasp, AlignedCloseCapturesAndLiftCarriesTheObject) {
  Rig rig = Rig::make("brown block");
  rig.world.reset_arm(rig.at_object());
  rig.go(rig.at_object(0.0, 1.0), 1.0);  // close
  ASSERT_TRUE(rig.world.held_object().has_value());
  EXPECT_EQ(rig.world.events().back().kind, GraspEvent::Kind::kCaptured);
  EXPECT_NEAR(rig.world.jaw_opening_m(), 0.045, 1e-9);  // jaws stall on the block
  JointState up = rig.at_object(0.0, 1.0);
  up.gantry_z_m += 0.10;
  rig.go(up, 2.0);
  EXPECT_NEAR(rig.world.objects()[0].pose.t.z(), 0.10, 0.002);
  EXPECT_EQ(rig.world.objects()[0].support, Support::kHeld);
}

TEST(Grasp, MisalignedCloseMissesAndLiftLeavesTheObject) {
  Rig rig = Rig::make("brown block");
  rig.world.reset_arm(rig.at_object(0.05));
  rig.go(rig.at_object(0.05, 1.0), 1.0);
  EXPECT_FALSE(rig.world.held_object().has_value());
  ASSERT_FALSE(rig.world.events().empty());
  EXPECT_EQ(rig.world.events().back().kind, GraspEvent::Kind::kMissed);
  EXPECT_EQ(rig.world.events().back().check.result, CaptureResult::kLateral);
  JointState up = rig.at_object(0.05, 1.0);
  up.gantry_z_m += 0.10;
  rig.go(up, 2.0);
  EXPECT_DOUBLE_EQ(rig.world.objects()[0].pose.t.z(), 0.0);
  EXPECT_EQ(rig.world.objects()[0].support, Support::kTable);
}

TEST(Grasp, LiftWithoutClosingFails) {
  Rig rig = Rig::make("pink bottle");
  rig.world.reset_arm(rig.at_object());
  JointState up = rig.at_object();
  up.gantry_z_m += 0.10;
  rig.go(up, 2.0);
  EXPECT_FALSE(rig.world.held_object().has_value());
  EXPECT_DOUBLE_EQ(rig.world.objects()[0].pose.t.z(), 0.0);
}

TEST(Grasp, TooLargeObjectIsNotCaptured) {
  Rig rig = Rig::make("cardboard box");
  rig.world.reset_arm(rig.at_object());
  rig.go(rig.at_object(0.0, 1.0), 1.0);
  EXPECT_FALSE(rig.world.held_object().has_value());
  ASSERT_FALSE(rig.world.events().empty());
  EXPECT_EQ(rig.world.events().back().check.result, CaptureResult::kTooLarge);
}

TEST(Grasp, ReleaseOverAShelfPlacesTheObjectOnItAtTheClawX) {
  Rig rig = Rig::make("blue block");
  rig.world.reset_arm(rig.at_object());
  rig.go(rig.at_object(0.0, 1.0), 1.0);
  ASSERT_TRUE(rig.world.held_object().has_value());
  const ShelfGeometry& s = rig.world.config().shelf;
  // Carry it level into the middle compartment (shelf 1 from the top) at x = 0.40.
  const ArmGeometry& g = rig.world.config().arm.geometry;
  const Eigen::Vector3d inside(0.40, 0.5 * (s.y_front_m + s.y_back_m), s.board_top_z(1) + 0.045);
  JointState lift = rig.at_object(0.0, 1.0);
  lift.gantry_z_m = 0.60;
  rig.go(lift, 4.0);
  rig.go(pose_for_claw(g, inside + Eigen::Vector3d(0, -0.25, 0.02), 0.0, 0.0, 0.0, 1.0), 5.0);
  rig.go(pose_for_claw(g, inside, 0.0, 0.0, 0.0, 1.0), 3.0);
  ASSERT_TRUE(rig.world.held_object().has_value());
  rig.go(pose_for_claw(g, inside, 0.0, 0.0, 0.0, 0.0), 1.0);  // open
  EXPECT_FALSE(rig.world.held_object().has_value());
  const ObjectState& o = rig.world.objects()[0];
  EXPECT_EQ(o.support, Support::kShelf);
  EXPECT_EQ(o.shelf, 1);
  EXPECT_NEAR(o.pose.t.x(), 0.40, 0.005);
  EXPECT_DOUBLE_EQ(o.pose.t.z(), s.board_top_z(1));
  EXPECT_EQ(rig.world.events().back().kind, GraspEvent::Kind::kReleased);

  // Ground truth in the shelf image: the placed box lies in the middle band.
  JointState away = pose_for_claw(g, inside + Eigen::Vector3d(0, -0.30, 0), 0.0, 0.0, 0.0, 0.0);
  rig.go(away, 3.0);
  Renderer r;
  const auto boxes = rig.world.placed_boxes(r);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_EQ(boxes[0].first, "blue block");
  const WorkspaceLayout lay = rig.world.workspace_layout();
  EXPECT_GT(boxes[0].second.cy, lay.shelves[1].y_min);
  EXPECT_LT(boxes[0].second.cy, lay.shelves[1].y_max);
}

TEST(Grasp, ReleaseOverTheTableDropsItThere) {
  Rig rig = Rig::make("yellow tape");
  rig.world.reset_arm(rig.at_object());
  rig.go(rig.at_object(0.0, 1.0), 1.0);
  ASSERT_TRUE(rig.world.held_object().has_value());
  JointState moved = rig.at_object(0.0, 1.0);
  moved.gantry_x_m += 0.1;
  rig.go(moved, 2.0);
  moved.claw = 0.0;
  rig.go(moved, 1.0);
  const ObjectState& o = rig.world.objects()[0];
  EXPECT_EQ(o.support, Support::kTable);
  EXPECT_NEAR(o.pose.t.x(), 0.40, 0.005);
  EXPECT_DOUBLE_EQ(o.pose.t.z(), 0.0);
  EXPECT_EQ(o.on_object, -1);
}

// Two blocks 10 cm apart on the table; the first is grasped and carried over the second.
Rig two_blocks(double second_x) {
  WorldConfig cfg;
  cfg.effector = {64, 48, 62.2};
  cfg.shelf_camera = {160, 120, 58.0};
  Scenario sc;
  sc.objects = {{"blue block", 0.30, 0.20, 0.0}, {"brown block", second_x, 0.20, 0.0}};
  auto w = World::create(cfg, sc);
  EXPECT_TRUE(w.ok());
  return Rig{std::move(*w)};
}

void carry_sideways_and_open(Rig& rig, double dx_m) {
  rig.world.reset_arm(rig.at_object());
  rig.go(rig.at_object(0.0, 1.0), 1.0);
  ASSERT_TRUE(rig.world.held_object().has_value());
  JointState moved = rig.at_object(0.0, 1.0);
  moved.gantry_x_m += dx_m;
  rig.go(moved, 2.0);
  moved.claw = 0.0;
  rig.go(moved, 1.0);
  ASSERT_FALSE(rig.world.held_object().has_value());
}

TEST(Grasp, ReleaseOverAnotherObjectRestsOnTopOfIt) {
  Rig rig = two_blocks(0.40);
  carry_sideways_and_open(rig, 0.10);
  const ObjectState& top = rig.world.objects()[0];
  const ObjectState& below = rig.world.objects()[1];
  EXPECT_EQ(top.support, Support::kTable);  // the stack stands on the table
  EXPECT_EQ(top.on_object, 1);
  EXPECT_NEAR(top.pose.t.z(), below.spec->extents_m().z(), 1e-12);  // on the brown block, not in it
  EXPECT_EQ(rig.world.events().back().kind, GraspEvent::Kind::kReleased);
  EXPECT_EQ(rig.world.events().back().on_object, 1);
}

TEST(Grasp, ReleaseBesideAnotherObjectRestsOnTheTable) {
  Rig rig = two_blocks(0.50);  // 10 cm past the drop point: footprints do not overlap
  carry_sideways_and_open(rig, 0.10);
  EXPECT_EQ(rig.world.objects()[0].on_object, -1);
  EXPECT_DOUBLE_EQ(rig.world.objects()[0].pose.t.z(), 0.0);
}

}  // namespace
}  // namespace grasp::sim
