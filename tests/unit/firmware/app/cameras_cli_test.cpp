// `grasp-fw list-cameras` and `grasp-fw probe` as a user runs them: the real binary in a child
// process (so a libcamera abort is an exit status here, 128 + SIGABRT, not a crash of the test),
// the real libcamera library, and this machine, which has no camera.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "grasp/image/file.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/testing/child_process.hpp"
#include "grasp/testing/temp_dir.hpp"

namespace fs = std::filesystem;
using grasp::testing::ProcessResult;
using grasp::testing::run_process;
using grasp::testing::TempDir;
using nlohmann::json;

namespace {

bool any_camera_nodes() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev", ec)) {
    const auto n = e.path().filename().string();
    if (n.rfind("media", 0) == 0 || n.rfind("video", 0) == 0) return true;
  }
  return false;
}

class CamerasCli : public ::testing::Test {
 protected:
  ProcessResult grasp_fw(std::vector<std::string> args) {
    args.insert(args.begin(), GRASP_FW_BINARY);
    return run_process(args, tmp_.path() / "out.log", 60'000);
  }
  fs::path write_json(const std::string& name, const json& j) {
    fs::path p = tmp_.path() / name;
    std::ofstream(p) << j.dump(2);
    return p;
  }
  // What the kernel shows for two exported PWM channels, so the servo opens without a device.
  json fake_sysfs_servo() {
    for (int ch = 0; ch < 2; ++ch) {
      const fs::path d = tmp_.path() / "sys/pwmchip0" / ("pwm" + std::to_string(ch));
      fs::create_directories(d);
      for (const char* f : {"period", "duty_cycle", "enable"}) std::ofstream(d / f) << "0\n";
    }
    std::ofstream(tmp_.path() / "sys/pwmchip0/export") << "";
    return {{"backend", "sysfs_pwm"},
            {"sysfs_pwm", {{"root", (tmp_.path() / "sys").string()}, {"channels", {{0, 0}, {0, 1}}}}}};
  }
  // A folder of three PNG frames of one size, for a replay camera.
  std::string frames(const std::string& name, std::uint32_t w, std::uint32_t h) {
    const fs::path d = tmp_.path() / name;
    fs::create_directories(d);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3, 90);
    for (int i = 0; i < 3; ++i) {
      const auto view = grasp::image::ImageView::packed(grasp::image::PixelLayout::kRgb8, rgb.data(), w, h);
      EXPECT_TRUE(grasp::image::write_png_file(d / ("00" + std::to_string(i) + ".png"), view).ok());
    }
    return d.string();
  }
  TempDir tmp_;
};

std::string shown(const ProcessResult& r) {
  return "exit " + (r.exit_code ? std::to_string(*r.exit_code) : std::string("(none)")) + ", output:\n" + r.output;
}

}  // namespace

TEST_F(CamerasCli, ListCamerasWithNoCameraExitsZeroAndSaysSo) {
  if (any_camera_nodes()) GTEST_SKIP() << "this machine has camera nodes";
  const auto r = grasp_fw({"list-cameras"});
  ASSERT_TRUE(r.exit_code.has_value()) << r.output;
  EXPECT_EQ(*r.exit_code, 0) << shown(r);
  EXPECT_NE(r.output.find("no cameras found (libcamera v"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera_auto_detect=1"), std::string::npos) << r.output;
}

// The shipped config names two libcamera cameras: probe opens both at once through one
// CameraManager, as run does, and reports each by name; no abort.
TEST_F(CamerasCli, ProbeOfTheShippedConfigNamesBothLibcameraCamerasAndExitsThree) {
  if (any_camera_nodes()) GTEST_SKIP() << "this machine has camera nodes";
  const fs::path psk = tmp_.path() / "psk";
  std::ofstream(psk) << std::string(64, 'a') << "\n";
  const auto r = grasp_fw({"probe", GRASP_DEPLOY_FIRMWARE_CONFIG, "--psk-file", psk.string()});
  ASSERT_TRUE(r.exit_code.has_value()) << r.output;
  EXPECT_NE(*r.exit_code, 128 + SIGABRT) << shown(r);
  EXPECT_EQ(*r.exit_code, 3) << shown(r);
  EXPECT_NE(r.output.find("\ncamera effector: no libcamera cameras found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\ncamera shelf: no libcamera cameras found"), std::string::npos) << r.output;
}

// What used to abort: `run` opening the shipped config's two libcamera cameras, each with its own
// CameraManager. Now both go through the one manager and fail by name (no camera here), exit 1.
TEST_F(CamerasCli, RunWithTheShippedTwoLibcameraCamerasFailsByNameNotByAbort) {
  if (any_camera_nodes()) GTEST_SKIP() << "this machine has camera nodes";
  std::ifstream shipped(GRASP_DEPLOY_FIRMWARE_CONFIG);
  json cfg = json::parse(shipped);
  cfg["link"] = {{"allow_unsigned", true}, {"host", "127.0.0.1"}};
  cfg["servo"] = fake_sysfs_servo();
  // run drives real servos only once calibrated: take both sections from the calibrated example.
  std::ifstream example(GRASP_EXAMPLE_FIRMWARE_CONFIG);
  const json calibrated = json::parse(example);
  cfg["control"] = calibrated.at("control");
  cfg["calibration"] = calibrated.at("calibration");
  const auto r = grasp_fw({"run", "--config", write_json("run.json", cfg).string()});
  ASSERT_TRUE(r.exit_code.has_value()) << r.output;
  EXPECT_NE(*r.exit_code, 128 + SIGABRT) << shown(r);
  EXPECT_EQ(*r.exit_code, 1) << shown(r);
  EXPECT_NE(r.output.find("camera effector: no libcamera cameras found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera shelf: no libcamera cameras found"), std::string::npos) << r.output;
}

TEST_F(CamerasCli, ProbeRefusesTwoLibcameraCamerasWithTheSameSelectorBeforeOpeningAny) {
  const json cfg = {{"link", {{"allow_unsigned", true}}},
                    {"cameras",
                     {{"effector", {{"backend", "libcamera"}, {"camera_model", "imx219"}}},
                      {"shelf", {{"backend", "libcamera"}, {"camera_model", "imx219"}}}}}};
  const auto r = grasp_fw({"probe", write_json("same.json", cfg).string()});
  ASSERT_TRUE(r.exit_code.has_value()) << r.output;
  EXPECT_EQ(*r.exit_code, 2) << shown(r);
  EXPECT_NE(r.output.find("cameras.shelf: selects the same camera as cameras.effector (model 'imx219')"),
            std::string::npos)
      << r.output;
}

TEST_F(CamerasCli, ProbeSnapshotWritesOneJpegPerCamera) {
  const json cfg = {{"link", {{"allow_unsigned", true}}},
                    {"servo", fake_sysfs_servo()},
                    {"cameras",
                     {{"effector", {{"backend", "replay"}, {"replay_dir", frames("eff", 160, 120)}, {"fps", 30}}},
                      {"shelf", {{"backend", "replay"}, {"replay_dir", frames("shelf", 320, 240)}, {"fps", 30}}}}}};
  const fs::path out = tmp_.path() / "snap";
  const auto r = grasp_fw({"probe", write_json("replay.json", cfg).string(), "--snapshot", out.string()});
  ASSERT_TRUE(r.exit_code.has_value()) << r.output;
  EXPECT_EQ(*r.exit_code, 0) << shown(r);
  EXPECT_NE(r.output.find("servo: ok, 2 channels"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera effector: ok, replay "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("camera shelf: snapshot " + (out / "shelf.jpg").string() + " (320x240, "), std::string::npos)
      << r.output;
  auto decoder = grasp::image::JpegDecoder::create();
  ASSERT_TRUE(decoder.ok());
  for (auto [name, w, h] : {std::tuple{"effector.jpg", 160u, 120u}, std::tuple{"shelf.jpg", 320u, 240u}}) {
    auto bytes = grasp::image::read_file(out / name, 1 << 20);
    ASSERT_TRUE(bytes.ok()) << name << ": " << bytes.error().message;
    auto info = decoder->inspect(*bytes);
    ASSERT_TRUE(info.ok()) << name << ": " << info.error().message;
    EXPECT_EQ(info->width, w) << name;
    EXPECT_EQ(info->height, h) << name;
  }
}
