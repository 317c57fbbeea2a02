#pragma once
// The kinematic engine: the geometric jaw-capture rule of grasp_model.hpp. A captured object
// moves rigidly with the claw; opening past its width releases it onto the shelf board, the
// table or the floor under it, stacked onto the highest object whose footprint it overlaps.
// No mass, friction or contact: the claw and carried objects pass through everything else.

#include "grasp/sim/physics.hpp"

namespace grasp::sim {

class KinematicEngine final : public PhysicsEngine {
 public:
  KinematicEngine(const ArmGeometry& geometry, const ShelfGeometry& shelf) : g_(geometry), shelf_(shelf) {}

  [[nodiscard]] Physics kind() const noexcept override { return Physics::kKinematic; }
  void substep(const SimArm& arm, double prev_open_m, double dt_s, SceneState& s) noexcept override;
  [[nodiscard]] Pose claw(const SimArm& arm) const override { return claw_pose(g_, arm.joints()); }
  [[nodiscard]] double jaw_opening_m(const SimArm& arm, const SceneState& s) const noexcept override;
  void reset_arm(const SimArm& arm, SceneState& s) noexcept override;
  void place_object(std::size_t index, SceneState& s) noexcept override;

 private:
  void update_grasp(const SimArm& arm, double prev_open_m, double open_m, SceneState& s) noexcept;
  void release_held(const SimArm& arm, SceneState& s) noexcept;

  ArmGeometry g_;
  ShelfGeometry shelf_;
  Pose held_relative_;  // claw -> object while held
  double held_width_m_ = 0.0;
  double held_claw_yaw_deg_ = 0.0;
  double closing_start_open_m_ = 0.0;
  bool closing_ = false;
};

}  // namespace grasp::sim
