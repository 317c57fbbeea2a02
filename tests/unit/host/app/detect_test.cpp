// grasp-host detect on generated images with the embedded detector: the --json shape, the box
// found where the object was drawn, the annotated PNG, and the errors for bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "run_cli.hpp"

namespace grasp::host {
namespace {

using grasp::testing::run_grasp_host;
using grasp::testing::TempDir;

constexpr int kWidth = 320;
constexpr int kHeight = 240;
// A red block drawn on a dark-grey table: x 48..112, y 72..136 (pixels).
constexpr double kBlockCx = 80.0 / kWidth;
constexpr double kBlockCy = 104.0 / kHeight;

std::filesystem::path write_scene(const std::filesystem::path& path) {
  cv::Mat bgr(kHeight, kWidth, CV_8UC3, cv::Scalar(60, 60, 60));
  cv::rectangle(bgr, cv::Point(48, 72), cv::Point(112, 136), cv::Scalar(30, 30, 210), cv::FILLED);
  cv::imwrite(path.string(), bgr);
  return path;
}

class Detect : public ::testing::Test {
 protected:
  TempDir dir_;
};

void expect_one_red_block(const std::string& json_text) {
  const auto j = nlohmann::json::parse(json_text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << json_text;
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j.size(), 1u) << j.dump();  // {"detections": [...]} and nothing else
  const auto& dets = j.at("detections");
  ASSERT_TRUE(dets.is_array());
  ASSERT_EQ(dets.size(), 1u) << j.dump();
  const auto& d = dets[0];
  EXPECT_EQ(d.at("label"), "red block");
  ASSERT_TRUE(d.at("box").is_array());
  ASSERT_EQ(d.at("box").size(), 4u);
  EXPECT_NEAR(d["box"][0].get<double>(), kBlockCx, 0.03);
  EXPECT_NEAR(d["box"][1].get<double>(), kBlockCy, 0.03);
  EXPECT_GT(d.at("logit").get<double>(), 0.0);
}

TEST_F(Detect, JsonHasOneBoxWhereTheRedBlockWasDrawnInAPng) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string(), "--query", "red block", "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  expect_one_red_block(r.out);
}

TEST_F(Detect, JsonHasOneBoxWhereTheRedBlockWasDrawnInAJpeg) {
  const auto img = write_scene(dir_.path() / "scene.jpg");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  expect_one_red_block(r.out);
}

TEST_F(Detect, WordsNameTheDetectorTheSizeAndEachDetection) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "-q", "blue ball"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("320x240, 1 detection(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("red block"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("blue ball"), std::string::npos) << r.out;  // nothing blue was drawn
}

TEST_F(Detect, PngWritesTheAnnotatedImage) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto out = dir_.path() / "boxes.png";
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--png", out.string()});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  const cv::Mat back = cv::imread(out.string());
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.cols, kWidth);
  EXPECT_EQ(back.rows, kHeight);
}

TEST_F(Detect, MissingImageIsARuntimeErrorNamingThePath) {
  const auto path = (dir_.path() / "absent.png").string();
  const auto r = run_grasp_host({"detect", path, "-q", "red block"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host detect: " + path + ": cannot open"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(Detect, UndecodableImageIsARuntimeError) {
  const auto path = dir_.path() / "truncated.jpg";
  grasp::testing::touch(path, std::string("\xFF\xD8\xFF\xE0 not really a jpeg", 22));
  const auto r = run_grasp_host({"detect", path.string(), "-q", "red block"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host detect: "), std::string::npos) << r.err;
}

TEST_F(Detect, NoQueryIsAUsageError) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--query"), std::string::npos) << r.err;
}

TEST_F(Detect, GdinoWithoutAModelOrWithoutLibtorchIsAUsageError) {
  const auto img = write_scene(dir_.path() / "scene.png");
  const auto r = run_grasp_host({"detect", img.string(), "-q", "red block", "--detector", "gdino"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host detect: --detector gdino"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace grasp::host
