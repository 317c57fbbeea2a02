#pragma once
// The MuJoCo engine (physics.hpp's Physics::kMujoco), built from scene_mjcf (mjcf.hpp) and loaded
// through a MuJoCo virtual file system, so nothing touches the disk.
//
// Each world substep: the servo models' output shafts become the position actuators' targets
// (fingers: half the closing travel each), their rates a velocity feed-forward (so the joints
// track the servos without the lag joint damping alone would add), gravity and Coriolis forces
// on the arm are compensated (qfrc_bias, a servo holds its pose), then MuJoCo steps in steps of
// MujocoParams::timestep_s. Object poses and supports are read back from the bodies.
//
// Held: both fingers touch the object. Captured when that begins, released when it has not held
// for release_after_s; a close to below min_grip_m on nothing reports the nearest object's
// geometric reason (grasp_model.hpp), as the kinematic engine does.
//
// Solver settings, and why: elliptic friction cones with impratio 10 (MuJoCo's advice for
// grasping: pyramidal cones and impratio 1 let held objects creep out of the jaws); condim 4 on
// the fingers (torsional friction, so a long object held off its centre does not swing about the
// jaw axis); a 2 ms step, one per world substep (solref 0.01 s spans 5 steps, stable for objects
// of 2 g; 1 ms cost twice as much and the tests pass on both); the Newton solver, 50 iterations.

#include <memory>

#include "grasp/proto/result.hpp"
#include "grasp/sim/physics.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {

// kUnsupported when this build has no MuJoCo; kInvalidArgument with MuJoCo's message when the
// generated model does not load.
Result<std::unique_ptr<PhysicsEngine>> make_mujoco_engine(const WorldConfig& cfg, const SimArm& arm, SceneState& s);

}  // namespace grasp::sim
