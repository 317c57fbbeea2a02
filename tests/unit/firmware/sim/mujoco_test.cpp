// The MuJoCo engine's physics: drops settle, the claw lifts and holds, fingers push, releases
// land on the shelf, runs repeat, and the arm follows the servos as the kinematic world's does.
#include <gtest/gtest.h>

#include <cmath>

#include "grasp/sim/mjcf.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {
namespace {

Scenario one_object(std::string name, double x_m = 0.30, double y_m = 0.20, double yaw_deg = 0.0) {
  Scenario sc;
  sc.seed = 7;
  sc.target = name;
  sc.objects.push_back(ObjectPlacement{std::move(name), x_m, y_m, yaw_deg});
  sc.arm_start = pose_for_claw(ArmGeometry{}, {0.30, 0.05, 0.20}, 0.0, 0.0, 0.0, 0.0);
  return sc;
}

World mujoco_world(const Scenario& sc) {
  WorldConfig cfg;
  cfg.physics = Physics::kMujoco;
  auto w = World::create(cfg, sc);
  EXPECT_TRUE(static_cast<bool>(w)) << (w ? "" : w.error().describe());
  return std::move(*w);
}

// Jaws open around the object's centre, the claw horizontal (pointing along +y).
JointState around(const World& w, std::size_t i, double claw = 0.0) {
  const ObjectState& o = w.objects()[i];
  return pose_for_claw(w.config().arm.geometry, o.pose.apply(o.spec->centre_m()), 0.0, 0.0, 0.0, claw);
}

void run(World& w, const JointState& q, double seconds) {
  w.arm().command_joints(q);
  for (int k = 0; k < static_cast<int>(seconds * 50.0); ++k) w.step(20'000);
}

// Grasps objects[0] and lifts it by `lift_m`.
void grasp_and_lift(World& w, double lift_m) {
  JointState q = around(w, 0);
  w.reset_arm(q);
  q.claw = 1.0;
  run(w, q, 0.8);
  q.gantry_z_m += lift_m;
  run(w, q, 1.5);
}

TEST(MujocoWorld, BuildsWhenMujocoIsAvailable) {
  ASSERT_TRUE(mujoco_available());
  const World w = mujoco_world(one_object("brown block"));
  EXPECT_EQ(w.physics(), Physics::kMujoco);
}

TEST(MujocoWorld, DroppedObjectSettlesOnTheTable) {
  World w = mujoco_world(one_object("brown block"));
  Pose high;
  high.R = rot_x(0.3) * rot_y(0.2);
  high.t = {0.30, 0.20, 0.15};
  ASSERT_TRUE(static_cast<bool>(w.place_object_at(0, high)));
  run(w, w.arm().joints(), 2.0);
  const ObjectState& o = w.objects()[0];
  EXPECT_EQ(o.support, Support::kTable);
  // A cube lands on one of its faces: its centre 2.25 cm up, within the contacts' softness.
  const Eigen::Vector3d c = o.pose.apply(o.spec->centre_m());
  EXPECT_NEAR(c.z(), 0.0225, 0.003);
  const Eigen::Matrix3d R = o.pose.R;
  const double up = std::max({std::abs(R(2, 0)), std::abs(R(2, 1)), std::abs(R(2, 2))});
  EXPECT_GT(up, 0.99);  // a face is down
  const std::uint64_t h = w.state_hash();
  run(w, w.arm().joints(), 0.5);
  EXPECT_NEAR(w.objects()[0].pose.t.z(), o.pose.t.z(), 1e-4);  // at rest
  (void)h;
}

TEST(MujocoWorld, ClosedClawLiftsABlockAndHoldsItForTwoSeconds) {
  World w = mujoco_world(one_object("brown block"));
  const double z0 = w.objects()[0].pose.t.z();
  grasp_and_lift(w, 0.10);
  ASSERT_TRUE(w.held_object().has_value());
  EXPECT_EQ(*w.held_object(), 0U);
  run(w, w.arm().joints(), 2.0);
  ASSERT_TRUE(w.held_object().has_value());
  EXPECT_GT(w.objects()[0].pose.t.z() - z0, 0.09);
  EXPECT_EQ(w.objects()[0].support, Support::kHeld);
  // The jaws stall on the block: the gap is its width, give or take the contacts' softness.
  EXPECT_NEAR(w.jaw_opening_m(), 0.045, 0.003);
  bool captured = false;
  for (const GraspEvent& e : w.events()) captured |= e.kind == GraspEvent::Kind::kCaptured && e.object == 0;
  EXPECT_TRUE(captured);
}

TEST(MujocoWorld, HeldObjectFallsWhenTheJawsOpen) {
  World w = mujoco_world(one_object("brown block"));
  grasp_and_lift(w, 0.10);
  ASSERT_TRUE(w.held_object().has_value());
  JointState q = w.arm().joints();
  q.claw = 0.0;
  run(w, q, 1.5);
  EXPECT_FALSE(w.held_object().has_value());
  EXPECT_EQ(w.objects()[0].support, Support::kTable);
  EXPECT_LT(w.objects()[0].pose.apply(w.objects()[0].spec->centre_m()).z(), 0.05);
  EXPECT_EQ(w.events().back().kind, GraspEvent::Kind::kReleased);
}

TEST(MujocoWorld, BlockKnockedByAFingerMoves) {
  World w = mujoco_world(one_object("brown block"));
  const Eigen::Vector3d start = w.objects()[0].pose.t;
  // The left finger's inner face 3 cm right of the block's right face: sweep 8 cm left.
  JointState q = around(w, 0);
  q.gantry_x_m += 0.045 + 0.0225 + 0.03;
  w.reset_arm(q);
  q.gantry_x_m -= 0.08;
  run(w, q, 1.5);
  const Eigen::Vector3d moved = w.objects()[0].pose.t - start;
  EXPECT_LT(moved.x(), -0.02);
  EXPECT_FALSE(w.held_object().has_value());
}

TEST(MujocoWorld, ObjectReleasedAboveTheShelfRestsOnTheBoard) {
  World w = mujoco_world(one_object("brown block"));
  const ShelfGeometry& s = w.config().shelf;
  Pose above;
  above.t = {0.30, 0.55, s.board_top_z(1) + 0.04};
  ASSERT_TRUE(static_cast<bool>(w.place_object_at(0, above)));
  run(w, w.arm().joints(), 1.5);
  const ObjectState& o = w.objects()[0];
  EXPECT_EQ(o.support, Support::kShelf);
  EXPECT_EQ(o.shelf, 1);
  EXPECT_NEAR(o.pose.t.z(), s.board_top_z(1), 0.003);
}

TEST(MujocoWorld, CarriedObjectOpenedOverTheShelfLandsOnTheBoard) {
  World w = mujoco_world(one_object("brown block"));
  grasp_and_lift(w, 0.05);
  ASSERT_TRUE(w.held_object().has_value());
  const ShelfGeometry& s = w.config().shelf;
  // Teleport the arm (the block goes with it) into the middle compartment, 4 cm above the board.
  JointState q = pose_for_claw(w.config().arm.geometry, {0.30, 0.54, s.board_top_z(1) + 0.045}, 0.0, 0.0, 0.0,
                               w.arm().joints().claw);
  w.reset_arm(q);
  run(w, q, 0.3);
  ASSERT_TRUE(w.held_object().has_value());
  q.claw = 0.0;
  run(w, q, 1.5);
  EXPECT_FALSE(w.held_object().has_value());
  EXPECT_EQ(w.objects()[0].support, Support::kShelf);
  EXPECT_EQ(w.objects()[0].shelf, 1);
}

TEST(MujocoWorld, SameSeedAndCommandsGiveTheSameTrajectory) {
  Scenario sc = *generate_scenario({Level::kHard, "yellow tape", {}, 11});
  auto trajectory = [&sc]() {
    World w = mujoco_world(sc);
    std::uint64_t h = 0;
    JointState q = w.arm().joints();
    for (int k = 0; k < 100; ++k) {
      q.gantry_x_m = 0.30 + 0.1 * std::sin(0.05 * k);
      q.gantry_z_m = 0.10 + 0.05 * std::cos(0.03 * k);
      q.pitch_deg = 40.0;
      q.claw = (k / 30) % 2 == 0 ? 0.0 : 1.0;
      w.arm().command_joints(q);
      w.step(20'000);
      h = h * 1099511628211ULL ^ w.state_hash();
    }
    return h;
  };
  EXPECT_EQ(trajectory(), trajectory());
}

TEST(MujocoWorld, ArmFollowsTheServosLikeTheKinematicWorldWithoutContact) {
  Scenario sc = one_object("brown block", 0.55, 0.05);  // out of the arm's way
  WorldConfig kcfg;
  auto kin = World::create(kcfg, sc);
  ASSERT_TRUE(static_cast<bool>(kin));
  World mj = mujoco_world(sc);
  JointState q = sc.arm_start;
  double worst_m = 0.0, worst_deg = 0.0;
  for (int k = 0; k < 150; ++k) {  // 3 s of sweeps through every joint
    q.gantry_x_m = 0.25 + 0.08 * std::sin(0.04 * k);
    q.gantry_y_m = 0.0 + 0.05 * std::sin(0.03 * k);
    q.gantry_z_m = 0.20 + 0.04 * std::cos(0.05 * k);
    q.yaw_deg = 20.0 * std::sin(0.05 * k);
    q.pitch_deg = 30.0 + 20.0 * std::sin(0.04 * k);
    q.roll_deg = 15.0 * std::sin(0.06 * k);
    q.claw = 0.5 + 0.5 * std::sin(0.05 * k);
    kin->arm().command_joints(q);
    mj.arm().command_joints(q);
    kin->step(20'000);
    mj.step(20'000);
    const Pose a = kin->claw(), b = mj.claw();
    worst_m = std::max(worst_m, (a.t - b.t).norm());
    const Eigen::AngleAxisd d(a.R.transpose() * b.R);
    worst_deg = std::max(worst_deg, rad_to_deg(std::abs(d.angle())));
    worst_m = std::max(worst_m, std::abs(kin->jaw_opening_m() - mj.jaw_opening_m()));
  }
  EXPECT_LT(worst_m, 0.003);
  EXPECT_LT(worst_deg, 1.0);
}

TEST(Mjcf, EveryCatalogueObjectHasARealMassAndFriction) {
  for (const ObjectSpec& o : catalogue()) {
    const PhysicalProps p = physical_props(o);
    EXPECT_GT(p.mass_kg, 0.001) << o.name;
    EXPECT_LT(p.mass_kg, 1.0) << o.name;
    EXPECT_GE(p.friction, 0.2) << o.name;
    EXPECT_NE(p.basis, "300 kg/m3 over its bounding box") << o.name << " is not in the table";
  }
}

}  // namespace
}  // namespace grasp::sim
