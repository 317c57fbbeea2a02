// Config: defaults, round trip, the shipped default_config.json, and rejection messages.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/control/config.hpp"

namespace grasp::control {
namespace {

using nlohmann::json;

std::string rejection(const json& j) {
  const auto r = parse_control_config(j);
  if (r.ok()) return "accepted";
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  return r.error().message;
}

TEST(ControlConfig, EmptyObjectGivesDefaults) {
  const auto r = parse_control_config(json::object());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(to_json(*r), to_json(ControlConfig{}));
}

TEST(ControlConfig, ShippedDefaultFileMatchesBuiltInDefaults) {
  std::ifstream f(GRASP_CONTROL_DEFAULT_CONFIG);
  ASSERT_TRUE(f) << GRASP_CONTROL_DEFAULT_CONFIG;
  const json j = json::parse(f);
  EXPECT_EQ(j, to_json(ControlConfig{}));
  const auto r = parse_control_config(j);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(to_json(*r), j);
}

TEST(ControlConfig, RoundTripsNonDefaultValues) {
  ControlConfig c;
  c.controller.alpha = 0.75;
  c.controller.s_pitch = -1;
  c.selection.strategy = SelectionStrategy::kRandom;
  c.selection.seed = 1234567890123ULL;
  c.selection.lock_enabled = false;
  c.fsm.stale_after_us = 250'500;  // 250.5 ms
  c.fsm.open_loop = true;
  c.fsm.approach_axis = Joint::kGantryY;
  c.fsm.approach_step_per_frame = 0.005;
  c.fsm.lift_to = 0.1;
  c.arm.joints[idx(Joint::kYaw)].min = -120.0;
  c.arm.actuator_count = 2;
  c.arm.actuators[1].name = "wrist";
  const auto r = parse_control_config(to_json(c));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->controller.alpha, 0.75);
  EXPECT_EQ(r->controller.s_pitch, -1);
  EXPECT_EQ(r->selection.strategy, SelectionStrategy::kRandom);
  EXPECT_EQ(r->selection.seed, 1234567890123ULL);
  EXPECT_FALSE(r->selection.lock_enabled);
  EXPECT_EQ(r->fsm.stale_after_us, 250'500);
  EXPECT_TRUE(r->fsm.open_loop);
  EXPECT_EQ(r->fsm.approach_axis, Joint::kGantryY);
  EXPECT_EQ(r->arm.joints[idx(Joint::kYaw)].min, -120.0);
  EXPECT_EQ(r->arm.actuator_count, 2u);
  EXPECT_EQ(r->arm.actuators[1].name, "wrist");
  EXPECT_EQ(to_json(*r), to_json(c));
}

TEST(ControlConfig, PartialSectionKeepsOtherDefaults) {
  const auto r =
      parse_control_config(json{{"controller", {{"gain", 2.5}}}, {"fsm", {{"search", {{"pitch_deg", -10}}}}}});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->controller.gain, 2.5);
  EXPECT_EQ(r->controller.alpha, ControllerConfig{}.alpha);
  EXPECT_EQ(r->fsm.search_pitch_deg, -10.0);
  EXPECT_EQ(r->fsm.search_yaw_max_deg, FsmConfig{}.search_yaw_max_deg);
}

TEST(ControlConfigRejects, AlphaOutOfRange) {
  EXPECT_EQ(rejection({{"controller", {{"alpha", 1.2}}}}), "controller.alpha: must be in [0, 0.99], got 1.2");
}

TEST(ControlConfigRejects, NegativeDeadband) {
  EXPECT_EQ(rejection({{"controller", {{"deadband", -0.1}}}}), "controller.deadband: must be in [0, 0.5], got -0.1");
}

TEST(ControlConfigRejects, WrongType) {
  EXPECT_EQ(rejection({{"controller", {{"gain", "high"}}}}), "controller.gain: must be a number, got \"high\"");
  EXPECT_EQ(rejection({{"fsm", {{"open_loop", 1}}}}), "fsm.open_loop: must be true or false, got 1");
  EXPECT_EQ(rejection({{"fsm", 3}}), "fsm: must be an object, got 3");
  EXPECT_EQ(rejection(json::array()), "config: must be an object, got []");
}

TEST(ControlConfigRejects, AxisSignNotUnit) {
  EXPECT_EQ(rejection({{"controller", {{"s_yaw", 0}}}}), "controller.s_yaw: must be -1 or +1, got 0");
  EXPECT_EQ(rejection({{"controller", {{"s_pitch", 1.0}}}}), "controller.s_pitch: must be -1 or +1, got 1.0");
}

TEST(ControlConfigRejects, UnknownKeysNameTheTypo) {
  EXPECT_EQ(rejection({{"controller", {{"alpah", 0.5}}}}),
            "controller.alpah: unknown key (allowed: deadband, alpha, gain, k_yaw_deg, k_pitch_deg, s_yaw, s_pitch)");
  EXPECT_EQ(rejection({{"contoller", json::object()}}),
            "contoller: unknown key (allowed: controller, selection, fsm, arm)");
  EXPECT_EQ(rejection({{"selection", {{"lock", {{"frame", 3}}}}}}),
            "selection.lock.frame: unknown key (allowed: enabled, margin, frames, match_radius)");
  EXPECT_EQ(rejection({{"arm", {{"joints", {{"elbow_deg", json::object()}}}}}}),
            "arm.joints.elbow_deg: unknown key (allowed: yaw_deg, pitch_deg, roll_deg, gantry_x_m, gantry_y_m, "
            "gantry_z_m, claw)");
}

TEST(ControlConfigRejects, IntegerFields) {
  EXPECT_EQ(rejection({{"fsm", {{"terminate_missed_frames", 0}}}}),
            "fsm.terminate_missed_frames: must be in [1, 100000], got 0");
  EXPECT_EQ(rejection({{"selection", {{"lock", {{"frames", 2.5}}}}}}),
            "selection.lock.frames: must be an integer, got 2.5");
  EXPECT_EQ(rejection({{"selection", {{"seed", -4}}}}), "selection.seed: must be in [0, 18446744073709551615], got -4");
}

TEST(ControlConfigRejects, EnumsListAllowedValues) {
  EXPECT_EQ(rejection({{"selection", {{"strategy", "best"}}}}),
            "selection.strategy: must be one of highest_logit, random, first, got \"best\"");
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"axis", "elbow"}}}}}}),
            "fsm.approach.axis: must be one of yaw_deg, pitch_deg, roll_deg, gantry_x_m, gantry_y_m, gantry_z_m, "
            "got \"elbow\"");
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"axis", "claw"}}}}}}),
            "fsm.approach.axis: must be one of yaw_deg, pitch_deg, roll_deg, gantry_x_m, gantry_y_m, gantry_z_m, "
            "got \"claw\"");
}

TEST(ControlConfigRejects, TimesInMilliseconds) {
  EXPECT_EQ(rejection({{"fsm", {{"stale_after_ms", 0}}}}), "fsm.stale_after_ms: must be in [1, 60000], got 0");
  EXPECT_EQ(rejection({{"fsm", {{"hold_timeout_ms", 1e9}}}}),
            "fsm.hold_timeout_ms: must be in [0, 600000], got 1000000000");
}

TEST(ControlConfigRejects, CrossFieldRanges) {
  EXPECT_EQ(rejection({{"fsm", {{"search", {{"yaw_min_deg", 30}, {"yaw_max_deg", 10}}}}}}),
            "fsm.search.yaw_max_deg: must be >= fsm.search.yaw_min_deg (30), got 10");
  EXPECT_EQ(rejection({{"arm", {{"joints", {{"yaw_deg", {{"min", 10}, {"max", -10}}}}}}}}),
            "arm.joints.yaw_deg.max: must be > arm.joints.yaw_deg.min (10), got -10");
  EXPECT_EQ(rejection({{"arm", {{"joints", {{"pitch_deg", {{"home", 60}}}}}}}}),
            "arm.joints.pitch_deg.home: must be in [-45, 45], got 60");
  EXPECT_EQ(rejection({{"arm", {{"joints", {{"claw", {{"max", -0.5}}}}}}}}),
            "arm.joints.claw.max: must be > arm.joints.claw.min (0), got -0.5");
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"lift_to", 0.9}}}}}}),
            "fsm.approach.lift_to: must be in [0, 0.75] (arm.joints.gantry_z_m), got 0.9");
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"step_per_frame", 0}}}}}}),
            "fsm.approach.step_per_frame: must be non-zero in [-1, 1], got 0");
}

TEST(ControlConfigRejects, SlewMustBePositive) {
  EXPECT_EQ(rejection({{"arm", {{"joints", {{"yaw_deg", {{"slew_per_tick", 0}}}}}}}}),
            "arm.joints.yaw_deg.slew_per_tick: must be in [1e-09, 1000], got 0");
}

TEST(ControlConfigRejects, BadActuators) {
  EXPECT_EQ(rejection({{"arm", {{"actuators", json::array()}}}}),
            "arm.actuators: must be an array of 1 to 8 actuators, got []");
  EXPECT_EQ(rejection({{"arm", {{"actuators", {{{"mix", {{"yaw_deg", 1}}}}}}}}}), "arm.actuators[0].name: required");
  EXPECT_EQ(rejection({{"arm", {{"actuators", {{{"name", ""}, {"mix", {{"yaw_deg", 1}}}}}}}}}),
            "arm.actuators[0].name: must not be empty");
  EXPECT_EQ(rejection({{"arm", {{"actuators", {{{"name", "a"}}}}}}}), "arm.actuators[0].mix: required");
  EXPECT_EQ(rejection({{"arm", {{"actuators", {{{"name", "a"}, {"mix", {{"wrist", 1}}}}}}}}}),
            "arm.actuators[0].mix.wrist: unknown key (allowed: yaw_deg, pitch_deg, roll_deg, gantry_x_m, gantry_y_m, "
            "gantry_z_m, claw)");
  EXPECT_EQ(
      rejection({{"arm",
                  {{"actuators",
                    {{{"name", "a"}, {"mix", {{"yaw_deg", 1}}}},
                     {{"name", "b"}, {"mix", {{"yaw_deg", 1}}}, {"pulse_min_us", 2000}, {"pulse_max_us", 1000}}}}}}}),
      "arm.actuators[1].pulse_max_us: must be > arm.actuators[1].pulse_min_us (2000), got 1000");
}

TEST(ControlConfig, SearchStationsDefaultToTheSingleSearchPosition) {
  const auto r = parse_control_config(json::object());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->fsm.search_station_count, 0u);
  EXPECT_EQ(to_json(*r)["fsm"]["search_stations"], json::array());
}

TEST(ControlConfig, SearchStationsAndGraspCheckRoundTrip) {
  const json j = {{"fsm",
                   {{"search_stations", {{0.1, 0.1, 0.3}, {0.3, 0.1, 0.3}, {0.5, 0.2, 0.25}}},
                    {"station_timeout_ms", 90000},
                    {"align_tolerance", 0.04},
                    {"verify_frames", 2},
                    {"verify_radius", 0.2},
                    {"verify_area_ratio", 0.4},
                    {"max_grasp_retries", 3},
                    {"grasp_when_exhausted", false}}}};
  const auto r = parse_control_config(j);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->fsm.search_station_count, 3u);
  EXPECT_EQ(r->fsm.search_stations[2].x_m, 0.5);
  EXPECT_EQ(r->fsm.search_stations[2].z_m, 0.25);
  EXPECT_EQ(r->fsm.station_timeout_us, 90'000'000);
  EXPECT_EQ(r->fsm.align_tolerance, 0.04);
  EXPECT_EQ(r->fsm.verify_frames, 2);
  EXPECT_EQ(r->fsm.max_grasp_retries, 3);
  EXPECT_FALSE(r->fsm.grasp_when_exhausted);
  EXPECT_EQ(to_json(*r)["fsm"]["search_stations"], j["fsm"]["search_stations"]);
  const auto again = parse_control_config(to_json(*r));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(to_json(*again), to_json(*r));
}

TEST(ControlConfigRejects, SearchStationsNameTheBadIndex) {
  EXPECT_EQ(rejection({{"fsm", {{"search_stations", {{0.1, 0.1, 0.3}, {0.2, 0.1}}}}}}),
            "fsm.search_stations[1]: must be an array of 3 numbers, got [0.2,0.1]");
  EXPECT_EQ(rejection({{"fsm", {{"search_stations", {{0.1, "a", 0.3}}}}}}),
            "fsm.search_stations[0][1]: must be a number, got \"a\"");
  EXPECT_EQ(rejection({{"fsm", {{"search_stations", {{0.1, 0.1, 0.3}, {0.2, 0.1, 0.9}}}}}}),
            "fsm.search_stations[1][2]: must be in [0, 0.75] (arm.joints.gantry_z_m), got 0.9");
  EXPECT_EQ(rejection({{"fsm", {{"search_stations", 3}}}}),
            "fsm.search_stations: must be an array of at most 8 [x_m, y_m, z_m] gantry positions, got 3");
  json nine = json::array();
  for (int i = 0; i < 9; ++i) nine.push_back({0.3, 0.2, 0.3});
  EXPECT_EQ(
      rejection({{"fsm", {{"search_stations", nine}}}}).rfind("fsm.search_stations: must be an array of at most 8", 0),
      0u);
}

TEST(ControlConfig, ApproachFloorRoundTrips) {
  const json j = {
      {"fsm",
       {{"approach",
         {{"floor_enabled", true}, {"floor_jaw_z_m", 0.012}, {"jaw_reach_m", 0.16}, {"orient_aspect", 1.3}}}}}};
  const auto r = parse_control_config(j);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->fsm.approach_floor_enabled);
  EXPECT_EQ(r->fsm.approach_floor_jaw_z_m, 0.012);
  EXPECT_EQ(r->fsm.jaw_reach_m, 0.16);
  EXPECT_EQ(r->fsm.orient_aspect, 1.3);
  EXPECT_EQ(ControlConfig{}.fsm.orient_aspect, 0.0);         // no quarter turn by default
  EXPECT_FALSE(ControlConfig{}.fsm.approach_floor_enabled);  // the paper's area rule alone by default
  const auto again = parse_control_config(to_json(*r));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(to_json(*again), to_json(*r));
}

TEST(ControlConfigRejects, ApproachFloorNeedsTheGantryZAxis) {
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"axis", "gantry_y_m"}, {"floor_enabled", true}}}}}}),
            "fsm.approach.floor_enabled: needs fsm.approach.axis gantry_z_m (the floor is a jaw height), got axis "
            "gantry_y_m");
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"jaw_reach_m", -0.1}}}}}}),
            "fsm.approach.jaw_reach_m: must be in [0, 10], got -0.1");
  EXPECT_EQ(rejection({{"fsm", {{"approach", {{"orient_aspect", 0.5}}}}}}),
            "fsm.approach.orient_aspect: must be 0 (off) or >= 1, got 0.5");
}

TEST(ControlConfigRejects, AlignToleranceAndGraspCheckRanges) {
  EXPECT_EQ(rejection({{"fsm", {{"align_tolerance", 0}}}}), "fsm.align_tolerance: must be in [0.001, 0.5], got 0");
  EXPECT_EQ(rejection({{"fsm", {{"verify_frames", -1}}}}), "fsm.verify_frames: must be in [0, 1000], got -1");
  EXPECT_EQ(rejection({{"fsm", {{"max_grasp_retries", 1.5}}}}), "fsm.max_grasp_retries: must be an integer, got 1.5");
  EXPECT_EQ(rejection({{"fsm", {{"station_timeout_ms", -5}}}}),
            "fsm.station_timeout_ms: must be in [0, 86400000], got -5");
}

TEST(ControlConfigRejects, ObjectMemoryRanges) {
  EXPECT_EQ(rejection({{"fsm", {{"max_object_attempts", -1}}}}),
            "fsm.max_object_attempts: must be in [0, 1000], got -1");
  EXPECT_EQ(rejection({{"fsm", {{"object_match_m", 0}}}}), "fsm.object_match_m: must be in [0.001, 1], got 0");
  EXPECT_EQ(rejection({{"fsm", {{"camera_tilt_deg", 95}}}}), "fsm.camera_tilt_deg: must be in [-90, 90], got 95");
  EXPECT_EQ(rejection({{"fsm", {{"object_timeout_ms", -1}}}}),
            "fsm.object_timeout_ms: must be in [0, 86400000], got -1");
}

}  // namespace
}  // namespace grasp::control
