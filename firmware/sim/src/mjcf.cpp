#include "grasp/sim/mjcf.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Geometry>

namespace grasp::sim {

namespace {

struct KnownProps {
  std::string_view name;
  double mass_kg;
  double friction;
  std::string_view basis;
};

// Masses of real objects of each kind; friction of the object's surface material against plastic
// or wood (engineering-table values: wood 0.5, hard plastic 0.4, cardboard and paper 0.5, foam
// 0.8, rubber 0.9, steel 0.35, ceramic 0.45, fruit skin 0.5).
constexpr std::array<KnownProps, 32> kProps = {{
    {"brown block", 0.045, 0.5, "4.5 cm pine cube (500 kg/m3)"},
    {"bubble wrap", 0.005, 0.5, "10 x 7 cm folded bubble wrap"},
    {"pink bottle", 0.030, 0.4, "empty 12 cm PET bottle with cap"},
    {"brown rectangular prism", 0.015, 0.5, "empty 9 cm cardboard box"},
    {"yellow tape", 0.060, 0.4, "full 7.5 cm roll of packing tape"},
    {"letter T", 0.004, 0.8, "15 mm EVA foam letter (100 kg/m3)"},
    {"black and yellow screwdriver", 0.060, 0.4, "17 cm screwdriver, plastic handle, steel shaft"},
    {"magenta marker", 0.012, 0.4, "13.5 cm felt-tip marker"},
    {"lime green scissors", 0.050, 0.35, "13 cm office scissors, steel blades"},
    {"orange block", 0.045, 0.5, "4.5 cm pine cube"},
    {"brown cylinder", 0.008, 0.5, "4 x 6 cm cardboard tube"},
    {"tan rectangular prism", 0.055, 0.5, "9 x 3.5 x 3.5 cm pine bar"},
    {"red bottle", 0.030, 0.4, "empty 12 cm PET bottle with cap"},
    {"pink highlighter", 0.010, 0.4, "12 cm highlighter"},
    {"orange tape", 0.060, 0.4, "full 7.5 cm roll of packing tape"},
    {"white tape", 0.050, 0.5, "7 cm roll of masking tape"},
    {"letter L", 0.004, 0.8, "15 mm EVA foam letter"},
    {"letter I", 0.002, 0.8, "15 mm EVA foam letter"},
    {"black and red screwdriver", 0.060, 0.4, "17 cm screwdriver"},
    {"purple marker", 0.012, 0.4, "13.5 cm felt-tip marker"},
    {"green scissors", 0.050, 0.35, "13 cm office scissors"},
    {"lime green marker", 0.012, 0.4, "13.5 cm felt-tip marker"},
    {"white paper", 0.005, 0.5, "folded A4 sheet"},
    {"blue cup", 0.020, 0.4, "6.5 x 8.5 cm plastic cup"},
    {"blue block", 0.045, 0.5, "4.5 cm pine cube"},
    {"blue ball", 0.040, 0.9, "6 cm hollow rubber ball"},
    {"metal can", 0.060, 0.35, "empty 6.6 x 11 cm tin can"},
    {"wrench", 0.080, 0.35, "16 cm steel open-end wrench"},
    {"spoon", 0.025, 0.35, "steel teaspoon"},
    {"green apple", 0.150, 0.5, "7 cm apple"},
    {"white mug", 0.300, 0.45, "ceramic mug"},
    {"cardboard box", 0.060, 0.5, "12 x 10 x 7 cm empty carton"},
}};

constexpr double kPadFriction = 0.1;  // fingers, table, shelf: the object's coefficient rules

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
std::string vec(double a, double b, double c) { return num(a) + " " + num(b) + " " + num(c); }
std::string vec(const Eigen::Vector3d& v) { return vec(v.x(), v.y(), v.z()); }
std::string quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

double part_volume(const Part& p) {
  const Eigen::Vector3d& s = p.size_m;
  switch (p.primitive) {
    case Primitive::kBox:
      return s.x() * s.y() * s.z();
    case Primitive::kCylinder:
      return kPi * 0.25 * s.x() * s.y() * s.z();
    case Primitive::kSphere:
      return kPi / 6.0 * s.x() * s.y() * s.z();
  }
  return s.x() * s.y() * s.z();
}

// A static box of the scenery from its bounds.
void scenery_box(std::string& x, std::string_view name, double x0, double x1, double y0, double y1, double z0,
                 double z1) {
  x += "    <geom name=\"" + std::string(name) + "\" type=\"box\" pos=\"" +
       vec(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)) + "\" size=\"" +
       vec(0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * (z1 - z0)) + "\"/>\n";
}

void add_scenery(std::string& x, const ShelfGeometry& s) {
  x += "    <geom name=\"floor\" type=\"plane\" pos=\"0.3 0.2 " + num(kFloorZ) + "\" size=\"3 3 0.1\"/>\n";
  // A plane, not a box: MuJoCo collides planes with every primitive analytically, a box with
  // cylinders and ellipsoids only through the general convex test (half the episode's time). The
  // price: the top extends past the table's edges (nothing falls off it).
  x += "    <geom name=\"table\" type=\"plane\" pos=\"0.3 0.2 0\" size=\"0.3 0.2 0.1\"/>\n";
  const double t = s.board_thickness_m;
  scenery_box(x, "cabinet", s.x_min_m, s.x_max_m, s.y_front_m, s.y_back_m, kFloorZ, s.bottom_z_m - t);
  for (int k = 0; k < s.count; ++k) {
    const double top = s.board_top_z(k);
    scenery_box(x, "board" + std::to_string(k), s.x_min_m, s.x_max_m, s.y_front_m, s.y_back_m, top - t, top);
  }
  scenery_box(x, "roof", s.x_min_m, s.x_max_m, s.y_front_m, s.y_back_m, s.roof_z(), s.roof_z() + t);
  scenery_box(x, "side_left", s.x_min_m - t, s.x_min_m, s.y_front_m, s.y_back_m, s.bottom_z_m - t, s.roof_z() + t);
  scenery_box(x, "side_right", s.x_max_m, s.x_max_m + t, s.y_front_m, s.y_back_m, s.bottom_z_m - t, s.roof_z() + t);
  scenery_box(x, "back", s.x_min_m, s.x_max_m, s.y_back_m, s.y_back_m + t, s.bottom_z_m, s.roof_z());
}

void add_object(std::string& x, std::size_t i, const ObjectState& o) {
  const PhysicalProps p = physical_props(*o.spec);
  double volume = 0.0;
  for (const Part& part : o.spec->parts) volume += part_volume(part);
  const double density = p.mass_kg / std::max(volume, 1e-9);
  x += "    <body name=\"object" + std::to_string(i) + "\" pos=\"" + vec(o.pose.t) + "\" quat=\"" + quat(o.pose.R) +
       "\">\n      <freejoint/>\n";
  const std::string common =
      "\" density=\"" + num(density) + "\" friction=\"" + num(p.friction) + " 0.001 0.0001\"/>\n";
  for (const Part& part : o.spec->parts) {
    const Eigen::Vector3d& s = part.size_m;
    std::string type, size;
    if (part.primitive == Primitive::kBox) {
      type = "box";
      size = vec(0.5 * s);
    } else if (part.primitive == Primitive::kCylinder) {
      type = "cylinder";
      size = num(0.25 * (s.x() + s.y())) + " " + num(0.5 * s.z());
    } else {
      type = "ellipsoid";
      size = vec(0.5 * s);
    }
    x += "      <geom type=\"" + type + "\" size=\"" + size + "\" pos=\"" + vec(part.offset_m) + "\" quat=\"" +
         quat(rpy_matrix(part.rpy_rad)) + common;
  }
  x += "    </body>\n";
}

// The gantry carriage at the wrist pivot, the differential wrist and the two-finger claw.
void add_arm(std::string& x, const ArmGeometry& g) {
  const double palm_len = g.wrist_to_jaw_m - 0.5 * g.jaw_length_m;
  const double finger_x = 0.5 * g.max_opening_m + 0.004;  // 8 mm thick fingers
  const std::string finger_geom = "\" size=\"" + vec(0.004, 0.5 * g.jaw_length_m, 0.5 * g.jaw_thickness_m) +
                                  "\" mass=\"0.02\" condim=\"4\" friction=\"" + num(kPadFriction) +
                                  " 0.003 0.0001\"/>\n";
  x += "    <body name=\"gantry\">\n"
       "      <inertial pos=\"0 0 0\" mass=\"0.5\" diaginertia=\"0.001 0.001 0.001\"/>\n"
       "      <joint name=\"gantry_x\" type=\"slide\" axis=\"1 0 0\" damping=\"250\"/>\n"
       "      <joint name=\"gantry_y\" type=\"slide\" axis=\"0 1 0\" damping=\"250\"/>\n"
       "      <joint name=\"gantry_z\" type=\"slide\" axis=\"0 0 1\" damping=\"250\"/>\n"
       "      <body name=\"yaw\">\n"
       "        <inertial pos=\"0 0 0\" mass=\"0.05\" diaginertia=\"0.0001 0.0001 0.0001\"/>\n"
       "        <joint name=\"yaw\" type=\"hinge\" axis=\"0 0 1\" armature=\"0.002\" damping=\"1.8\"/>\n"
       "        <body name=\"pitch\">\n"
       "          <inertial pos=\"0 0 0\" mass=\"0.05\" diaginertia=\"0.0001 0.0001 0.0001\"/>\n"
       "          <joint name=\"pitch\" type=\"hinge\" axis=\"-1 0 0\" armature=\"0.002\" damping=\"1.8\"/>\n"
       "          <body name=\"roll\">\n"
       "            <joint name=\"roll\" type=\"hinge\" axis=\"0 1 0\" armature=\"0.002\" damping=\"1.8\"/>\n"
       "            <geom name=\"wrist\" type=\"box\" pos=\"" +
       vec(0.0, 0.5 * palm_len, 0.0) + "\" size=\"" + vec(0.025, 0.5 * palm_len, 0.02) +
       "\" mass=\"0.15\" friction=\"" + num(kPadFriction) +
       " 0.001 0.0001\"/>\n"
       "            <site name=\"claw\" pos=\"" +
       vec(0.0, g.wrist_to_jaw_m, 0.0) + "\"/>\n";
  for (int side = 0; side < 2; ++side) {
    const std::string name = side == 0 ? "finger_l" : "finger_r";
    const double sx = side == 0 ? -1.0 : 1.0;
    x += "            <body name=\"" + name + "\" pos=\"" + vec(sx * finger_x, g.wrist_to_jaw_m, 0.0) +
         "\">\n              <joint name=\"" + name + "\" type=\"slide\" axis=\"" + vec(-sx, 0.0, 0.0) +
         "\" limited=\"true\" range=\"0 " + num(0.5 * g.max_opening_m) +
         "\" armature=\"0.01\" damping=\"15\"/>\n"
         "              <geom name=\"" +
         name + "\" type=\"box" + finger_geom + "            </body>\n";
  }
  x += "          </body>\n        </body>\n      </body>\n    </body>\n";
}

void add_actuators(std::string& x, const MujocoParams& p) {
  auto pos = [&x](std::string_view joint, double kp, double force) {
    x += "    <position joint=\"" + std::string(joint) + "\" kp=\"" + num(kp) +
         "\" forcelimited=\"true\" forcerange=\"" + num(-force) + " " + num(force) + "\"/>\n";
  };
  x += "  <actuator>\n";
  for (auto j : {kMjGantryX, kMjGantryY, kMjGantryZ}) pos(j, 20000.0, 80.0);
  for (auto j : {kMjYaw, kMjPitch, kMjRoll}) pos(j, 200.0, 2.0);
  for (auto j : {kMjFingerL, kMjFingerR}) pos(j, 2000.0, p.grip_force_n);
  x += "  </actuator>\n";
}

}  // namespace

PhysicalProps physical_props(const ObjectSpec& spec) {
  for (const KnownProps& k : kProps) {
    if (k.name == spec.name) return PhysicalProps{k.mass_kg, k.friction, k.basis};
  }
  // Not in the table: 300 kg/m3 over its bounding box, plastic.
  const Eigen::Vector3d e = spec.extents_m();
  return PhysicalProps{300.0 * e.x() * e.y() * e.z(), 0.4, "300 kg/m3 over its bounding box"};
}

std::string scene_mjcf(const WorldConfig& cfg, std::span<const ObjectState> objects) {
  const MujocoParams& p = cfg.mujoco;
  std::string x;
  x.reserve(16384);
  x += "<mujoco model=\"grasp\">\n  <compiler angle=\"radian\" inertiafromgeom=\"auto\"/>\n";
  x += "  <option timestep=\"" + num(p.timestep_s) + "\" gravity=\"0 0 -9.81\" cone=\"elliptic\" impratio=\"" +
       num(p.impratio) + "\" integrator=\"Euler\" solver=\"Newton\" iterations=\"50\" tolerance=\"1e-8\"/>\n";
  x += "  <size nconmax=\"400\" njmax=\"1600\"/>\n";
  x += "  <default>\n    <geom condim=\"3\" friction=\"" + num(kPadFriction) +
       " 0.001 0.0001\" solref=\"0.01 1\" solimp=\"0.95 0.99 0.001\"/>\n  </default>\n";
  x += "  <worldbody>\n";
  add_scenery(x, cfg.shelf);
  add_arm(x, cfg.arm.geometry);
  for (std::size_t i = 0; i < objects.size(); ++i) add_object(x, i, objects[i]);
  x += "  </worldbody>\n  <contact>\n    <exclude body1=\"finger_l\" body2=\"finger_r\"/>\n  </contact>\n";
  add_actuators(x, p);
  x += "</mujoco>\n";
  return x;
}

}  // namespace grasp::sim
