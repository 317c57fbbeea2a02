// The object memory's camera model (control/table_point.hpp, configured by control_config_for_sim)
// against the simulator's own effector camera: a table point the sim projects to a pixel must map
// back to the same table point. Catches sign or offset mismatches between the two.
#include <gtest/gtest.h>

#include "grasp/control/table_point.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/experiments/sim_config.hpp"
#include "grasp/sim/arm.hpp"
#include "grasp/sim/render.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {
namespace {

TEST(TablePointInSim, ControlsCameraModelMatchesTheSimulatedEffectorCamera) {
  const sim::WorldConfig world;
  const control::ControlConfig cfg = control_config_for_sim(world, LatencyConfig{});
  const sim::ArmGeometry& geo = world.arm.geometry;
  const control::CameraMount mount = control::camera_mount(cfg.fsm);
  int checked = 0;
  for (double yaw : {-40.0, 0.0, 35.0}) {
    for (double pitch : {40.0, 55.0}) {
      sim::JointState q;
      q.yaw_deg = yaw;
      q.pitch_deg = pitch;
      q.gantry_x_m = 0.30;
      q.gantry_y_m = 0.05;
      q.gantry_z_m = 0.30;
      const auto cam = sim::CameraModel::from_hfov(sim::effector_camera_pose(geo, q), 640, 480, geo.camera_hfov_deg);
      control::ArmView view;
      view.x_m = q.gantry_x_m;
      view.y_m = q.gantry_y_m;
      view.z_m = q.gantry_z_m;
      view.yaw_deg = yaw;
      view.pitch_deg = pitch;
      view.s_yaw = cfg.controller.s_yaw;
      view.s_pitch = cfg.controller.s_pitch;
      for (double x = 0.05; x <= 0.55; x += 0.05) {
        for (double y = 0.0; y <= 0.40; y += 0.05) {
          Eigen::Vector2d px;
          if (!cam.project(Eigen::Vector3d(x, y, 0.0), px)) continue;
          const double cx = px.x() / 640.0;
          const double cy = px.y() / 480.0;
          if (cx < 0.0 || cx > 1.0 || cy < 0.0 || cy > 1.0) continue;
          const auto p = control::table_point(view, mount, cx, cy, cfg.fsm.table_z_m);
          ASSERT_TRUE(p) << "yaw " << yaw << " pitch " << pitch << " at " << x << ", " << y;
          EXPECT_NEAR(p->x(), x, 0.002) << "yaw " << yaw << " pitch " << pitch << " at " << x << ", " << y;
          EXPECT_NEAR(p->y(), y, 0.002) << "yaw " << yaw << " pitch " << pitch << " at " << x << ", " << y;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 50);
}

}  // namespace
}  // namespace grasp::experiments
