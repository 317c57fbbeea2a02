#include "grasp/host_report/task_recorder.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "grasp/image/jpeg.hpp"
#include "grasp/testing/test_task.hpp"

namespace grasp::host_report {
namespace {

GoalState red_on_top() { return grasp::testing::red_objects_top_shelf_task(3).goal; }

std::vector<std::uint8_t> jpeg(int w = 64, int h = 48) {
  image::RgbImage img;
  img.resize(w, h);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(i * 5);
  return image::encode_jpeg(img, 80).value();
}

struct Rig {
  std::int64_t now_us = 0;
  TaskRecorder rec{3, red_on_top(), [this] { return now_us; }};
  std::vector<std::uint8_t> bytes = jpeg();
  const std::string robot = "pi-1";

  std::uint64_t capture_us = 0;  // the robot's clock, advanced by the test

  void frame(CameraId cam, std::vector<Detection> dets, double s = 0.0, std::uint32_t task = 3) {
    proto::FrameView v;
    v.camera = cam;
    v.capture_time_us = capture_us;
    v.width = 64;
    v.height = 48;
    v.jpeg = bytes;
    proto::DetectionsMsg m;
    m.camera = cam;
    m.detections = std::move(dets);
    m.goal_similarity = s;
    m.timings.decode_us = 500;
    m.timings.inference_us = 1500;
    rec.on_frame(host_link::FrameRecord{robot, task, v, m});
  }
  void state(const std::string& s, std::uint32_t placed = 0) {
    proto::TelemetryMsg t;
    t.fsm_state = s;
    t.placed = placed;
    rec.on_telemetry(robot, t);
  }
};

const Detection kRedOnTop{"red objects", Box{0.5, 0.2, 0.1, 0.1}, 0.9};
const Detection kRedOnTable{"red objects", Box{0.5, 0.9, 0.1, 0.1}, 0.8};

TEST(TaskRecorder, DoneOnlyAfterTheRobotWorkedOnTheTask) {
  Rig r;
  r.state("IDLE");
  r.state("DONE");  // a DONE from before this task's work (e.g. the previous task) is not the end
  EXPECT_FALSE(r.rec.done());
  r.state("SEARCH");
  EXPECT_FALSE(r.rec.done());
  r.state("DONE", 1);
  EXPECT_TRUE(r.rec.done());
}

TEST(TaskRecorder, KeepsTheFirstDetectionAndTheFirstFrameOfEachStateBounded) {
  Rig r;
  r.state("SEARCH");
  r.frame(CameraId::kEffector, {});           // no detection yet, but the first SEARCH frame
  r.frame(CameraId::kEffector, {kRedOnTop});  // first detection
  r.frame(CameraId::kEffector, {kRedOnTop});  // same state: not kept
  r.state("ALIGN");
  r.frame(CameraId::kEffector, {kRedOnTop});  // first ALIGN frame
  const auto m = r.rec.metrics();
  EXPECT_EQ(m["effector_frames"], 4);
  EXPECT_EQ(m["key_frames"], 3);  // SEARCH, first detection, ALIGN
  // Frames of another task are not this report's.
  r.frame(CameraId::kEffector, {kRedOnTop}, 0.0, 4);
  EXPECT_EQ(r.rec.metrics()["effector_frames"], 4);
  for (int i = 0; i < 40; ++i) {
    r.state(i % 2 ? "APPROACH" : "GRASP");
    r.frame(CameraId::kEffector, {kRedOnTop});
  }
  EXPECT_EQ(r.rec.metrics()["key_frames"], kMaxKeyFrames);  // bounded
  const auto dir = std::filesystem::temp_directory_path() / ("grasp_report_test_" + std::to_string(::getpid()));
  ASSERT_TRUE(r.rec.write(dir).ok());
  EXPECT_TRUE(std::filesystem::exists(dir / "contact_sheet.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "goal.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "final_shelf.png"));  // no shelf frame came
  std::filesystem::remove_all(dir);
}

TEST(TaskRecorder, KeyFrameTimesAreTheRobotsTaskTimeNotTheHostsClock) {
  Rig r;
  r.capture_us = 40'000'000;  // the robot's clock when the task's first frame was captured
  r.state("SEARCH");
  r.frame(CameraId::kEffector, {});
  // The simulator runs ten times faster than the host's clock: 27 s of task in 2.7 s wall.
  r.now_us = 2'700'000;
  r.capture_us = 67'000'000;
  r.state("ALIGN");
  r.frame(CameraId::kEffector, {kRedOnTop});
  const auto t = r.rec.metrics()["key_frames_t_s"];
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[0].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(t[1].get<double>(), 27.0);
}

TEST(TaskRecorder, MetricsCarryTheLastShelfViewsSimilarityAndPlacementCheck) {
  Rig r;
  r.state("SEARCH");
  r.now_us = 1'000'000;
  r.frame(CameraId::kShelf, {kRedOnTable}, 0.1);
  auto m = r.rec.metrics();
  EXPECT_FALSE(m["placement_check"].get<bool>());  // the red object is still on the table
  EXPECT_EQ(m["placement_violations"], 1);
  r.now_us = 5'000'000;
  r.frame(CameraId::kShelf, {kRedOnTop}, 0.7);
  r.state("DONE", 1);
  m = r.rec.metrics();
  EXPECT_TRUE(m["placement_check"].get<bool>());
  EXPECT_DOUBLE_EQ(m["similarity_final"].get<double>(), 0.7);
  EXPECT_DOUBLE_EQ(m["similarity_max"].get<double>(), 0.7);
  EXPECT_EQ(m["placed_by_fsm"], 1);
  EXPECT_EQ(m["final_state"], "DONE");
  EXPECT_NEAR(m["host_inference_ms"]["p50"].get<double>(), 1.5, 1e-9);
  EXPECT_NEAR(m["wall_s"].get<double>(), 5.0, 1e-9);
  ASSERT_EQ(m["timeline"].size(), 2u);
  EXPECT_EQ(m["timeline"][1]["to"], "DONE");
  EXPECT_NE(r.rec.progress().find("DONE"), std::string::npos);

  const auto dir = std::filesystem::temp_directory_path() / ("grasp_report_test2_" + std::to_string(::getpid()));
  ASSERT_TRUE(r.rec.write(dir).ok());
  for (const char* f : {"goal.png", "contact_sheet.png", "final_shelf.png", "metrics.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  std::ifstream in(dir / "metrics.json");
  const auto back = nlohmann::json::parse(in, nullptr, false);
  EXPECT_EQ(back["instruction"], "put the red objects on the top shelf");
  std::filesystem::remove_all(dir);
}

TEST(TaskRecorder, AnUnwritableFolderIsAnErrorNamingIt) {
  Rig r;
  const auto file = std::filesystem::temp_directory_path() / ("grasp_report_file_" + std::to_string(::getpid()));
  std::ofstream(file) << "x";
  const auto s = r.rec.write(file / "sub");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find(file.string()), std::string::npos);
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace grasp::host_report
