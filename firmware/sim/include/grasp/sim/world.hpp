#pragma once
// The simulated world: a 60 x 40 cm table, a shelf unit with N shelves behind it, the
// objects of a scenario, the gantry arm and the two cameras. Time is lockstep: the world
// only moves when the caller calls step(dt_us).
//
// Layout (world frame, metres; see geometry.hpp): table top z = 0 over x [0, 0.60],
// y [0, 0.40]. The shelf unit stands behind the table: x [0.05, 0.55], y [0.45, 0.65],
// boards with top surfaces at bottom_z + k * spacing (k = 0 is the BOTTOM board), a roof
// above the highest compartment. Shelf indices in this API count from the TOP (0 = top
// shelf), matching WorkspaceLayout::shelves. The shelf camera looks horizontally at the
// shelf from the front (58 deg horizontal FOV).
//
// Not thread-safe: share a World between threads through SimWorld (sim_hal.hpp).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "grasp/proto/goal.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"
#include "grasp/sim/arm.hpp"
#include "grasp/sim/grasp_model.hpp"
#include "grasp/sim/objects.hpp"
#include "grasp/sim/physics.hpp"
#include "grasp/sim/render.hpp"
#include "grasp/sim/scenario.hpp"

namespace grasp::sim {

struct CameraSpec {
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  double hfov_deg = 62.2;
};

struct WorldConfig {
  SimArmConfig arm = default_sim_arm_config();
  ShelfGeometry shelf;
  CameraSpec effector{640, 480, 62.2};      // PiCam v2
  CameraSpec shelf_camera{640, 480, 58.0};  // Logitech Brio 100 (the paper's 58 deg, taken as horizontal)
  Eigen::Vector3d shelf_camera_eye_m{0.30, -0.55, 0.40};
  Eigen::Vector3d shelf_camera_target_m{0.30, 0.55, 0.40};
  Lighting lighting;                // base lighting; each run varies it from the seed
  double lighting_variation = 1.0;  // 0 = exactly `lighting`, 1 = the default spread
  // Table top surface. A colour detector cannot find brown objects on a brown table, so the
  // experiments use a neutral one (experiments/); the default is the wood look.
  Rgb table_colour{176, 128, 80};
  Texture table_texture = Texture::kWoodGrain;
  std::int64_t max_substep_us = 2000;     // physics substep
  Physics physics = Physics::kKinematic;  // physics.hpp
  MujocoParams mujoco;                    // Physics::kMujoco only

  [[nodiscard]] Status validate() const;
};

class World {
 public:
  static Result<World> create(const WorldConfig& cfg, const Scenario& scenario);

  // Advance time by dt_us (> 0), in substeps of at most max_substep_us.
  void step(std::int64_t dt_us) noexcept;
  [[nodiscard]] std::int64_t now_us() const noexcept { return scene_.now_us; }

  // Arm access: commands go to the actuators; joints() reads their output shafts.
  [[nodiscard]] SimArm& arm() noexcept { return arm_; }
  [[nodiscard]] const SimArm& arm() const noexcept { return arm_; }
  [[nodiscard]] JointState joints() const noexcept { return arm_.joints(); }
  // The claw frame (jaw midpoint) as the engine has it: MuJoCo's claw body lags the servos.
  [[nodiscard]] Pose claw() const { return engine_->claw(arm_); }
  [[nodiscard]] Physics physics() const noexcept { return engine_->kind(); }
  // Arm-scenery contacts so far (MuJoCo: the claw hit the table or the shelf; kinematic: 0).
  [[nodiscard]] std::uint32_t arm_scenery_contacts() const noexcept { return engine_->arm_scenery_contacts(); }
  // Jaw gap now: the servo's opening, but never less than a held object's width.
  [[nodiscard]] double jaw_opening_m() const noexcept;

  [[nodiscard]] std::span<const ObjectState> objects() const noexcept { return scene_.objects; }
  [[nodiscard]] std::optional<std::size_t> held_object() const noexcept { return scene_.held; }
  [[nodiscard]] std::optional<std::size_t> find(std::string_view name) const noexcept;
  [[nodiscard]] std::span<const GraspEvent> events() const noexcept { return scene_.events; }
  [[nodiscard]] const Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const WorldConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const Lighting& lighting() const noexcept { return lighting_; }

  // Cameras.
  [[nodiscard]] CameraModel camera(CameraId id) const;
  // Fill `items` (cleared first) with what camera `id` sees. The effector view leaves out
  // the arm itself (its jaws are outside the PiCam's field of view).
  void draw_list(CameraId id, std::vector<DrawItem>& items) const;
  // Noise seed for a frame of camera `id` at the current time (same state -> same pixels).
  [[nodiscard]] std::uint64_t frame_seed(CameraId id) const noexcept;
  // Render the camera's current view. gt (optional) receives per-object ground truth.
  RenderStats render(CameraId id, Renderer& renderer, image::RgbImage& out,
                     std::vector<GroundTruthBox>* gt = nullptr) const;

  // Ground truth of placement: the shelf-image boxes of every object resting on a shelf
  // (visible boxes from a shelf-camera render, labelled with the object's name).
  [[nodiscard]] std::vector<std::pair<std::string, Box>> placed_boxes(Renderer& renderer) const;
  // The shelf compartments as seen by the shelf camera, top to bottom ("top", "middle",
  // "bottom" for 3 shelves), for the planner's goal boxes.
  [[nodiscard]] WorkspaceLayout workspace_layout() const;
  // Shelf index (from the top) whose compartment contains the world point, if any.
  [[nodiscard]] std::optional<int> shelf_at(const Eigen::Vector3d& p) const noexcept;

  // Teleport (tests and scenario set-up): arm to a pose, or an object to a resting place.
  void reset_arm(const JointState& q) noexcept;
  Status place_object(std::size_t index, double x_m, double y_m, double yaw_deg);
  // Teleport an object to any pose, at rest (tests: a drop). The kinematic engine leaves it
  // hanging there; MuJoCo lets it fall.
  Status place_object_at(std::size_t index, const Pose& pose);

  // Fingerprint of the dynamic state (time, actuators, object poses) for determinism checks.
  [[nodiscard]] std::uint64_t state_hash() const noexcept;

 private:
  void substep(double dt_s) noexcept;

  WorldConfig cfg_;
  Scenario scenario_;
  SimArm arm_;
  Lighting lighting_;
  SceneState scene_;
  std::vector<DrawItem> scenery_;
  std::unique_ptr<PhysicsEngine> engine_;
};

}  // namespace grasp::sim
