#pragma once
// The MuJoCo model (MJCF) of a scene, generated from the world's config and its objects, and the
// physical properties of the catalogue's objects. Pure string building: needs no MuJoCo, so a
// build without it can still print the model.
//
// What the model holds (world frame and units of world.hpp):
//   scenery   the table top (a plane at z = 0: it extends past the table's edges), the shelf unit (cabinet, boards,
//   roof, side
//             panels, back) and the floor plane, all static geoms of the world body;
//   objects   one free body per object, one geom per catalogue Part (box, cylinder, ellipsoid), so
//             the compounds (screwdriver, scissors, letters, wrench, spoon) have their shapes; the
//             body's mass is the object's, spread over its parts by volume;
//   arm       gantry (three slide joints at the wrist pivot), yaw (z), pitch (about -x), roll
//             (about y), a wrist block and two fingers on slide joints across the claw's x axis,
//             each joint driven by a position actuator. The claw frame is the site "claw".
//
// Friction: MuJoCo combines two geoms' coefficients by taking the larger, so the fingers, table
// and shelf carry a low 0.1 and every contact with an object uses that object's coefficient: it
// is the object's material against plastic finger pads or a wooden board.

#include <span>
#include <string>
#include <string_view>

#include "grasp/sim/world.hpp"

namespace grasp::sim {

struct PhysicalProps {
  double mass_kg = 0.05;
  double friction = 0.5;   // sliding, against the pads and the boards
  std::string_view basis;  // what the figure is (for the README's table)
};

// The object's mass and friction: a real object of that kind (mjcf.cpp's table says which).
PhysicalProps physical_props(const ObjectSpec& spec);

// Joint names in the model, in control::Joint's order of the arm, then the two fingers.
inline constexpr std::string_view kMjGantryX = "gantry_x", kMjGantryY = "gantry_y", kMjGantryZ = "gantry_z",
                                  kMjYaw = "yaw", kMjPitch = "pitch", kMjRoll = "roll", kMjFingerL = "finger_l",
                                  kMjFingerR = "finger_r";

// The MJCF of the world: cfg's shelf, arm geometry and MuJoCo settings, the objects at their poses
// (body "object<i>" for objects[i]).
std::string scene_mjcf(const WorldConfig& cfg, std::span<const ObjectState> objects);

}  // namespace grasp::sim
