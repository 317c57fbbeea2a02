#pragma once
// The world's physics engines. World owns the scene (objects, events, what the claw holds) and the
// servo models; an engine decides what the objects do each substep once the servos have moved:
//
//   kKinematic  the geometric jaw-capture rule (grasp_model.hpp): a captured object moves with the
//               claw, a released one is stacked onto what lies under it. No mass, no friction, no
//               contact. Its runs are the experiments' reference (docs/experiments/).
//   kMujoco     MuJoCo rigid-body physics (mujoco_engine.hpp): every object a free body with its
//               own mass and friction, the gantry, wrist and both fingers driven by position
//               actuators that follow the servo models' output shafts; held = squeezed by both
//               fingers. Only when built with MuJoCo (GRASP_HAVE_MUJOCO).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "grasp/proto/result.hpp"
#include "grasp/sim/arm.hpp"
#include "grasp/sim/geometry.hpp"
#include "grasp/sim/grasp_model.hpp"
#include "grasp/sim/objects.hpp"

namespace grasp::sim {

enum class Physics : std::uint8_t { kKinematic, kMujoco };
std::string_view to_string(Physics p) noexcept;
// "kinematic" | "mujoco"; kInvalidArgument names the accepted values.
Result<Physics> parse_physics(std::string_view name);
// True when this build has the MuJoCo engine.
bool mujoco_available() noexcept;

// MuJoCo's settings (ignored by the kinematic engine). Why these values: mujoco_engine.hpp.
struct MujocoParams {
  double timestep_s = 0.002;      // MuJoCo step (one per world substep of 2 ms)
  double grip_force_n = 12.0;     // per finger: a hobby-servo claw squeezes ~10-15 N
  double impratio = 10.0;         // friction-to-normal impedance ratio (less slip in grasps)
  double settle_s = 0.3;          // objects settle this long at creation (not world time)
  double release_after_s = 0.03;  // both fingers off a held object this long = released
  [[nodiscard]] Status validate() const;
};

enum class Support : std::uint8_t { kTable, kShelf, kHeld, kFloor };
std::string_view to_string(Support s) noexcept;

struct ObjectState {
  std::size_t catalogue_index = 0;
  const ObjectSpec* spec = nullptr;
  Pose pose;             // object frame -> world (origin: footprint centre, z up when resting)
  double yaw_rad = 0.0;  // resting yaw
  Support support = Support::kTable;
  int shelf = -1;  // shelf index from the top when support == kShelf
  // Released over other objects on that surface, it rests on the highest one under its
  // footprint (index into objects(); -1 = directly on the table/shelf board). `support`
  // stays the surface the stack stands on.
  int on_object = -1;
};

struct GraspEvent {
  enum class Kind : std::uint8_t { kCaptured, kMissed, kReleased };
  Kind kind = Kind::kMissed;
  std::int64_t time_us = 0;
  int object = -1;                    // index into objects(), -1 = no object near the jaws
  CaptureCheck check;                 // for kCaptured / kMissed: the nearest object's check
  Support support = Support::kTable;  // for kReleased: where it landed
  int shelf = -1;
  int on_object = -1;  // for kReleased: the object it landed on, -1 = the surface
};

struct ShelfGeometry {
  int count = 3;
  double x_min_m = 0.05, x_max_m = 0.55;
  double y_front_m = 0.45, y_back_m = 0.65;
  double bottom_z_m = 0.15;  // top surface of the bottom board
  double spacing_m = 0.17;   // board to board
  double board_thickness_m = 0.015;

  // Top surface of shelf `index_from_top` (0 = top shelf).
  [[nodiscard]] double board_top_z(int index_from_top) const noexcept {
    return bottom_z_m + spacing_m * (count - 1 - index_from_top);
  }
  [[nodiscard]] double roof_z() const noexcept { return bottom_z_m + spacing_m * count; }
  [[nodiscard]] Status validate() const;
  // Shelf index (from the top) whose compartment contains the world point, if any.
  [[nodiscard]] std::optional<int> compartment_at(const Eigen::Vector3d& p) const noexcept;
};

inline constexpr double kFloorZ = -0.75;  // the room's floor, below the table top

// What the engines share with World: the dynamic scene.
struct SceneState {
  std::vector<ObjectState> objects;
  std::vector<GraspEvent> events;
  std::optional<std::size_t> held;
  std::int64_t now_us = 0;

  void push_event(const GraspEvent& e);
};

class PhysicsEngine {
 public:
  PhysicsEngine() = default;
  PhysicsEngine(const PhysicsEngine&) = delete;
  PhysicsEngine& operator=(const PhysicsEngine&) = delete;
  virtual ~PhysicsEngine() = default;

  [[nodiscard]] virtual Physics kind() const noexcept = 0;
  // One substep of dt_s: the servos have just stepped (`arm` shows their new output shafts),
  // `prev_open_m` is the servo opening before they did.
  virtual void substep(const SimArm& arm, double prev_open_m, double dt_s, SceneState& s) noexcept = 0;
  // The claw frame (jaw midpoint) in the world, and the gap between the jaws.
  [[nodiscard]] virtual Pose claw(const SimArm& arm) const = 0;
  [[nodiscard]] virtual double jaw_opening_m(const SimArm& arm, const SceneState& s) const noexcept = 0;
  // Teleports: the arm to the servos' state, object `index` to the pose World has just set.
  virtual void reset_arm(const SimArm& arm, SceneState& s) noexcept = 0;
  virtual void place_object(std::size_t index, SceneState& s) noexcept = 0;
  // Contacts of the arm with the scenery (table, shelf) so far: a collision count.
  [[nodiscard]] virtual std::uint32_t arm_scenery_contacts() const noexcept { return 0; }
};

}  // namespace grasp::sim
