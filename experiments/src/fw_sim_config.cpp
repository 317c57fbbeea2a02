#include "grasp/experiments/fw_sim_config.hpp"

#include "grasp/app/config.hpp"
#include "grasp/calib/homography.hpp"
#include "grasp/control/config.hpp"
#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/latency.hpp"
#include "grasp/experiments/sim_config.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {

Result<nlohmann::json> firmware_sim_config(const FwSimConfigOptions& o) {
  if (o.reply_latency_ms < 0 || !(o.effector_fps > 0.0) || !(o.shelf_period_s > 0.0)) {
    return make_error(ErrorCode::kInvalidArgument, "sim config: latency >= 0, fps > 0 and shelf period > 0 required");
  }
  // The daemon's sim world is the default one (wood table): the same arm and cameras as the
  // experiments' world, so the arm-derived control config and the calibration carry over.
  const sim::WorldConfig world;
  // The homography depends on the arm, shelf and camera geometry only; the markers are found
  // against the plain table of the experiments' world (on wood grain most are missed).
  auto cal = calibrate_in_sim(experiment_world_config());
  if (!cal) return cal.error();

  // The lockstep link delivers each reply reply_latency after capture, one frame in flight.
  LatencyConfig lat;
  lat.name = "lockstep";
  lat.uplink_ms = 0.0;
  lat.downlink_ms = 0.0;
  lat.inference_ms = static_cast<double>(o.reply_latency_ms);
  lat.camera_fps = o.effector_fps;

  app::FwConfig fw;
  fw.loop.rate_hz = 1e6 / static_cast<double>(kLoopPeriodUs);
  fw.loop.lock_memory = false;  // a sim run needs no locked memory (and may not be allowed it)
  fw.servo.backend = app::ServoBackend::kSim;
  fw.effector_camera.backend = app::CameraBackend::kSim;
  fw.effector_camera.capture = {640, 480, hal::PixelFormat::kYuv420, o.effector_fps};
  fw.shelf_camera.backend = app::CameraBackend::kSim;
  fw.shelf_camera.capture = {640, 480, hal::PixelFormat::kYuv420, 1.0 / o.shelf_period_s};
  fw.control = control_config_for_sim(world, lat);

  nlohmann::json j = app::to_json(fw);
  j["calibration"] = calib::to_json(cal->calibration.shelf);
  j["link"] = {{"host", "127.0.0.1"}, {"port", 7700}, {"robot_name", "grasp-sim"}};
  j["run"] = {{"backend", "sim"},
              {"sim_seed", o.sim_seed},
              {"sim_reply_latency_ms", o.reply_latency_ms},
              {"telemetry_period_ms", 20},
              {"stats_interval_s", 0}};
  return j;
}

Result<nlohmann::json> host_sim_config(const FwSimConfigOptions& o) {
  auto scenario = sim::sorting_scenario(o.sim_seed);
  if (!scenario) return scenario.error();
  auto world = sim::World::create(sim::WorldConfig{}, *scenario);
  if (!world) return world.error();
  const GoalState layout_only{"", world->workspace_layout(), {}};
  nlohmann::json j;
  j["planner"] = {{"workspace", to_json(layout_only)["workspace"]}};
  j["stats_interval_s"] = 0;
  return j;
}

}  // namespace grasp::experiments
