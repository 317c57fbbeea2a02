#include "grasp/experiments/episode.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/sim_config.hpp"

namespace grasp::experiments {
namespace {

EpisodeSpec easy_trial(std::uint64_t seed) {
  EpisodeSpec s;
  s.kind = EpisodeKind::kGraspLift;
  s.level = sim::Level::kEasy;
  s.target = "brown block";
  s.seed = seed;
  return s;
}

TEST(EpisodeRunner, SeededEasyTrialCompletesWithAGraspAndLift) {
  auto r = run_episode(easy_trial(1));
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_TRUE(r->success) << r->outcome;
  EXPECT_TRUE(r->detected);
  EXPECT_TRUE(r->grasped);
  EXPECT_TRUE(r->lifted);
  EXPECT_EQ(r->final_state, "PLACE");  // the trial ends when LIFT completes
  // Paper latency: one detection per ~3.5 s, and the measured columns show it.
  EXPECT_GT(r->frames, 3u);
  EXPECT_NEAR(r->network_mean_s, 3.54, 0.6);
  // Lockstep: far faster than real time.
  EXPECT_LT(r->wall_s, r->total_s / 10.0);
}

TEST(EpisodeRunner, ANewTaskWhileLiftingDoesNotDropTheObject) {
  // The task switch in the simulated world: the task arrives again, as a new one, the moment the
  // arm starts lifting. The object stays in the claw and the lift completes (before, SEARCH
  // opened the claw at once and the object fell).
  EpisodeSpec s = easy_trial(1);
  s.retask_in_state = "LIFT";
  auto r = run_episode(s);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_TRUE(r->grasped);
  EXPECT_TRUE(r->lifted) << r->outcome;
  EXPECT_TRUE(r->success) << r->outcome;
  EXPECT_EQ(r->final_state, "PLACE");
}

TEST(EpisodeRunner, SameSeedGivesTheSameEpisode) {
  auto a = run_episode(easy_trial(4));
  auto b = run_episode(easy_trial(4));
  auto c = run_episode(easy_trial(5));
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->trajectory_hash, b->trajectory_hash);
  EXPECT_EQ(a->outcome, b->outcome);
  EXPECT_DOUBLE_EQ(a->total_s, b->total_s);
  EXPECT_DOUBLE_EQ(a->network_mean_s, b->network_mean_s);
  EXPECT_EQ(a->frames, b->frames);
  EXPECT_NE(a->trajectory_hash, c->trajectory_hash);
}

#ifdef GRASP_HAVE_MUJOCO
TEST(EpisodeRunner, EasyTrialRunsEndToEndOnMujocoAndRepeatsFromItsSeed) {
  EpisodeSpec s = easy_trial(1001);
  s.physics = sim::Physics::kMujoco;
  auto a = run_episode(s);
  ASSERT_TRUE(a.ok()) << a.error().describe();
  // Lifted 3 cm and squeezed by both fingers through the hold after LIFT.
  EXPECT_TRUE(a->success) << a->outcome;
  EXPECT_TRUE(a->grasped);
  EXPECT_TRUE(a->lifted);
  EXPECT_TRUE(a->final_state == "PLACE" || a->final_state == "RELEASE") << a->final_state;
  auto b = run_episode(s);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->trajectory_hash, b->trajectory_hash);
  // Another engine, another trajectory from the same seed.
  auto k = run_episode(easy_trial(1001));
  ASSERT_TRUE(k.ok());
  EXPECT_NE(a->trajectory_hash, k->trajectory_hash);
}
#endif

TEST(EpisodeRunner, UnknownTargetIsAnErrorNamingIt) {
  EpisodeSpec s = easy_trial(1);
  s.target = "purple unicorn";
  auto r = run_episode(s);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("purple unicorn"), std::string::npos);
}

TEST(SimCalibration, FitsFromDetectedMarkersWithCentimetreError) {
  auto r = calibrate_in_sim(experiment_world_config());
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_GE(r->points.size(), 12u);
  EXPECT_LT(r->rms_error_m, 0.02);
  EXPECT_LT(r->holdout_rms_m, 0.03);
  EXPECT_EQ(r->calibration.shelf.points, r->points.size());
}

TEST(SortingEpisode, ShortEndToEndSortRunsAndIsScoredAgainstGroundTruth) {
  EpisodeSpec s;
  s.kind = EpisodeKind::kSort;
  s.seed = 3;
  s.instruction = "Put the blue objects on the top shelf";
  s.time_limit_s = 400.0;
  auto r = run_episode(s);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->goal.groups.size(), 1u);
  EXPECT_EQ(r->goal.groups[0].query, "blue objects");
  EXPECT_EQ(r->objects_of_interest, 3u);  // blue cup, blue block, blue ball
  EXPECT_LE(r->placed_correctly, r->objects_of_interest);
  EXPECT_GT(r->shelf_frames, 0u);
  EXPECT_GE(r->similarity_final, 0.0);
  EXPECT_LE(r->similarity_final, 1.0);
  EXPECT_GT(r->final_shelf.width, 0u);
  EXPECT_EQ(r->success, r->placed_correctly == r->objects_of_interest && r->misplaced == 0);
}

TEST(SimControlConfig, SearchesEverySortStationAndLoadsAsAFirmwareConfig) {
  const control::ControlConfig c = control_config_for_sim(experiment_world_config(), LatencyConfig{});
  const auto stations = sort_search_stations();
  ASSERT_EQ(c.fsm.search_station_count, stations.size());
  for (std::size_t i = 0; i < stations.size(); ++i) {
    EXPECT_EQ(c.fsm.search_stations[i].x_m, stations[i].x_m) << i;
    EXPECT_EQ(c.fsm.search_stations[i].y_m, stations[i].y_m) << i;
  }
  // The first station is the pose the arm starts from (the home pose).
  EXPECT_EQ(c.fsm.search_stations[0].x_m, search_start_pose().gantry_x_m);
  // Without a deadband the no-smoothing ablation must still be able to finish ALIGN.
  EXPECT_GT(c.fsm.align_tolerance, 0.0);
  // The work-surface stop uses the sim arm's own jaw reach, with the jaws above the table top (z = 0).
  EXPECT_TRUE(c.fsm.approach_floor_enabled);
  EXPECT_EQ(c.fsm.jaw_reach_m, experiment_world_config().arm.geometry.wrist_to_jaw_m);
  EXPECT_GT(c.fsm.approach_floor_jaw_z_m, 0.0);
  EXPECT_GE(c.fsm.orient_aspect, 1.0);  // the quarter turn for boxes along the jaws
  // What the daemon would load: the same config through the firmware's JSON parser.
  const auto parsed = control::parse_control_config(control::to_json(c));
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(control::to_json(*parsed), control::to_json(c));
}

}  // namespace
}  // namespace grasp::experiments
