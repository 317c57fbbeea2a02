#include "grasp/perception/scene_state.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace grasp::perception {
namespace {

TEST(SceneState, DetectionsJsonHasExactlyLabelBoxLogit) {
  const std::vector<Detection> dets = {{"pink bottle", {0.5, 0.25, 0.1, 0.2}, 0.75}};
  const auto j = detections_to_json(dets);
  EXPECT_EQ(j.dump(), R"({"detections":[{"box":[0.5,0.25,0.1,0.2],"label":"pink bottle","logit":0.75}]})");
}

TEST(SceneState, RoundTripsThroughJson) {
  SceneState s;
  s.frame = 42;
  s.camera = CameraId::kEffector;
  s.timestamp_us = 123456;
  s.width = 640;
  s.height = 480;
  s.detections = {{"blue objects", {0.1, 0.2, 0.3, 0.4}, 0.9}, {"red", {0.5, 0.5, 0.0, 0.0}, 0.0}};
  const auto j = scene_state_to_json(s);
  EXPECT_EQ(j["camera"], "effector");
  auto back = scene_state_from_json(j);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->frame, 42U);
  EXPECT_EQ(back->camera, CameraId::kEffector);
  EXPECT_EQ(back->width, 640);
  EXPECT_EQ(back->detections, s.detections);
}

TEST(SceneState, BadFieldsAreNamed) {
  auto j = nlohmann::json::parse(R"({"detections":[{"label":"a","box":[0.5,0.5,0.1,0.1],"logit":0.5},
                                                    {"label":"b","box":[0.5,"x",0.1,0.1],"logit":0.5}]})");
  auto r = scene_state_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("detections[1].box[1]"), std::string::npos);
  j["detections"][1]["box"][1] = 0.5;
  j["detections"][1]["logit"] = 1.5;
  r = scene_state_from_json(j);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("detections[1].logit"), std::string::npos);
  j["detections"][1]["logit"] = 0.5;
  j["camera"] = "kitchen";
  EXPECT_NE(scene_state_from_json(j).error().message.find("camera"), std::string::npos);
}

TEST(SceneState, WritesAFileAReaderCanParse) {
  const auto path = std::filesystem::temp_directory_path() / "grasp_scene_state_test.json";
  SceneState s;
  s.frame = 7;
  s.detections = {{"blue objects", {0.1, 0.2, 0.3, 0.4}, 0.9}};
  ASSERT_TRUE(write_scene_state(path, s).ok());
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  std::filesystem::remove(path);
  EXPECT_EQ(j["frame"], 7);
  EXPECT_EQ(j["detections"][0]["label"], "blue objects");
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
}

TEST(SceneState, UnwritableDirectoryIsAnIoError) {
  const auto st = write_scene_state("/nonexistent-dir/x.json", SceneState{});
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kIo);
}

}  // namespace
}  // namespace grasp::perception
