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
#include "grasp/sim/render.hpp"
#include "grasp/sim/scenario.hpp"

namespace grasp::sim {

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
};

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
  std::int64_t max_substep_us = 2000;  // physics substep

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

class World {
 public:
  static Result<World> create(const WorldConfig& cfg, const Scenario& scenario);

  // Advance time by dt_us (> 0), in substeps of at most max_substep_us.
  void step(std::int64_t dt_us) noexcept;
  [[nodiscard]] std::int64_t now_us() const noexcept { return now_us_; }

  // Arm access: commands go to the actuators; joints() reads their output shafts.
  [[nodiscard]] SimArm& arm() noexcept { return arm_; }
  [[nodiscard]] const SimArm& arm() const noexcept { return arm_; }
  [[nodiscard]] JointState joints() const noexcept { return arm_.joints(); }
  [[nodiscard]] Pose claw() const { return claw_pose(cfg_.arm.geometry, arm_.joints()); }
  // Jaw gap now: the servo's opening, but never less than a held object's width.
  [[nodiscard]] double jaw_opening_m() const noexcept;

  [[nodiscard]] std::span<const ObjectState> objects() const noexcept { return objects_; }
  [[nodiscard]] std::optional<std::size_t> held_object() const noexcept { return held_; }
  [[nodiscard]] std::optional<std::size_t> find(std::string_view name) const noexcept;
  [[nodiscard]] std::span<const GraspEvent> events() const noexcept { return events_; }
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

  // Fingerprint of the dynamic state (time, actuators, object poses) for determinism checks.
  [[nodiscard]] std::uint64_t state_hash() const noexcept;

 private:
  void substep(double dt_s) noexcept;
  void update_grasp(double prev_open_m, double open_m) noexcept;
  void release_held() noexcept;

  WorldConfig cfg_;
  Scenario scenario_;
  SimArm arm_;
  Lighting lighting_;
  std::vector<ObjectState> objects_;
  std::vector<DrawItem> scenery_;
  std::vector<GraspEvent> events_;
  std::optional<std::size_t> held_;
  Pose held_relative_;  // claw -> object while held
  double held_width_m_ = 0.0;
  double held_claw_yaw_deg_ = 0.0;
  double closing_start_open_m_ = 0.0;
  bool closing_ = false;
  std::int64_t now_us_ = 0;
};

}  // namespace grasp::sim
