// The daemon's whole config file through grasp::app::load_daemon_config, the one parser that
// `grasp-fw run`, `check-config` and `probe` share.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/app/daemon.hpp"
#include "grasp/testing/temp_dir.hpp"

using grasp::app::DaemonConfigLoad;
using grasp::app::load_daemon_config;
using grasp::app::parse_daemon_config;
using grasp::app::RunOptions;
using nlohmann::json;

namespace {

constexpr const char* kPskHex = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

// A key file the tests point the config at (the shipped files name /etc/grasp/psk, which a
// build machine does not have; the service's own key is checked on the Pi).
class DaemonConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    psk_ = dir_.path() / "psk";
    std::ofstream(psk_) << kPskHex << "\n";
    opts_.psk_file = psk_.string();
  }
  // The file `j` plus a key, so only what a test breaks can fail.
  DaemonConfigLoad parse(const json& j) const { return parse_daemon_config(j, opts_); }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    auto p = dir_.path() / name;
    std::ofstream(p) << text;
    return p;
  }

  grasp::testing::TempDir dir_;
  std::filesystem::path psk_;
  RunOptions opts_;
};

std::string joined(const std::vector<std::string>& errors) {
  std::string s;
  for (const auto& e : errors) s += e + "\n";
  return s;
}

bool has_error_starting(const DaemonConfigLoad& r, const std::string& prefix) {
  return std::any_of(r.errors.begin(), r.errors.end(), [&](const std::string& e) { return e.rfind(prefix, 0) == 0; });
}

const json kCalibration = json::parse(R"({"shelf_to_gantry": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    "plane_axes": ["gantry_x_m", "gantry_z_m"], "fixed_axis": "gantry_y_m", "fixed_m": 0.3})");

}  // namespace

TEST_F(DaemonConfigTest, ShippedDeployConfigPasses) {
  opts_.config_path = GRASP_DEPLOY_FIRMWARE_CONFIG;
  const auto r = load_daemon_config(opts_);
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->link.host, "192.168.1.10");
  EXPECT_EQ(r.config->link.psk.size(), 32u);
  EXPECT_EQ(r.config->run.stats_interval_s, 60);
  EXPECT_EQ(r.config->fw.servo.backend, grasp::app::ServoBackend::kPca9685);
  EXPECT_EQ(r.config->fw.servo.pca9685_channels, r.config->fw.control.arm.actuator_count);
}

TEST_F(DaemonConfigTest, ShippedExampleConfigPasses) {
  opts_.config_path = GRASP_FW_EXAMPLE_CONFIG;
  const auto r = load_daemon_config(opts_);
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->link.port, 7700);
  EXPECT_EQ(r.config->fw.effector_camera.backend, grasp::app::CameraBackend::kLibcamera);
  EXPECT_EQ(r.config->fw.servo.pca9685_channels, r.config->fw.control.arm.actuator_count);
}

TEST_F(DaemonConfigTest, AllSectionsTogetherAreAccepted) {
  const auto r = parse(json{{"link", {{"host", "10.0.0.2"}, {"port", 7701}}},
                            {"run", {{"backend", "sim"}, {"sim_seed", 7}}},
                            {"calibration", kCalibration},
                            {"loop", {{"rate_hz", 100}}},
                            {"jpeg", {{"quality", 70}}}});
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->link.port, 7701);
  EXPECT_EQ(r.config->run.sim_seed, 7);
  EXPECT_EQ(r.config->calibration.fixed_m, 0.3);
  EXPECT_EQ(r.config->fw.loop.rate_hz, 100.0);
  // run.backend "sim" puts the servo and the effector camera on the simulator.
  EXPECT_EQ(r.config->fw.servo.backend, grasp::app::ServoBackend::kSim);
  EXPECT_EQ(r.config->fw.effector_camera.backend, grasp::app::CameraBackend::kSim);
}

TEST_F(DaemonConfigTest, BadValueInEachDaemonSectionIsNamed) {
  EXPECT_EQ(joined(parse(json{{"link", {{"port", 0}}}}).errors), "link.port: must be in [1, 65535], got 0\n");
  EXPECT_EQ(joined(parse(json{{"link", {{"backoff", {{"jitter", 2.0}}}}}}).errors),
            "link.backoff.jitter: must be in [0, 1], got 2\n");
  EXPECT_EQ(joined(parse(json{{"run", {{"telemetry_period_ms", 5}}}}).errors),
            "run.telemetry_period_ms: must be in [20, 60000], got 5\n");
  EXPECT_EQ(joined(parse(json{{"run", {{"backend", "gpu"}}}}).errors),
            "run.backend: must be one of config, sim, replay, hardware, got \"gpu\"\n");
  json calib = kCalibration;
  calib["shelf_to_gantry"][1] = {0, 1};
  EXPECT_EQ(joined(parse(json{{"calibration", calib}}).errors),
            "calibration.shelf_to_gantry[1]: must be an array of 3 numbers, got [0,1]\n");
  EXPECT_EQ(joined(parse(json{{"loop", {{"rate_hz", 2000}}}}).errors),
            "loop.rate_hz: must be in [1, 1000], got 2000\n");
}

TEST_F(DaemonConfigTest, EverySectionAtFaultIsReportedInOnePass) {
  json calib = kCalibration;
  calib["fixed_axis"] = "gantry_w_m";
  const auto r = parse(json{{"link", {{"port", 0}}},
                            {"run", {{"stats_interval_s", -1}}},
                            {"calibration", calib},
                            {"loop", {{"rate_hz", 0}}},
                            {"servo", {{"backend", "pwm"}}},
                            {"jpeg", {{"quality", 101}}}});
  EXPECT_FALSE(r.config);
  ASSERT_EQ(r.errors.size(), 6u) << joined(r.errors);
  for (const char* key : {"link.port:", "run.stats_interval_s:", "calibration.fixed_axis:", "loop.rate_hz:",
                          "servo.backend:", "jpeg.quality:"}) {
    EXPECT_TRUE(has_error_starting(r, key)) << key << " missing from:\n" << joined(r.errors);
  }
}

TEST_F(DaemonConfigTest, UnknownKeysAreNamedInEverySection) {
  EXPECT_EQ(joined(parse(json{{"lnk", json::object()}}).errors),
            "lnk: unknown key (allowed: link, run, calibration, loop, servo, cameras, jpeg, control)\n");
  EXPECT_EQ(joined(parse(json{{"link", {{"prot", 7700}}}}).errors),
            "link.prot: unknown key (allowed: host, port, robot_name, psk_hex, psk_file, allow_unsigned, link_id, "
            "heartbeat_period_ms, heartbeat_miss_limit, connect_timeout_ms, handshake_timeout_ms, max_payload, "
            "backoff)\n");
  EXPECT_EQ(joined(parse(json{{"link", {{"backoff", {{"max", 1}}}}}}).errors),
            "link.backoff.max: unknown key (allowed: initial_ms, max_ms, multiplier, jitter)\n");
  EXPECT_EQ(joined(parse(json{{"run", {{"backnd", "sim"}}}}).errors),
            "run.backnd: unknown key (allowed: backend, sim_seed, shutdown_timeout_ms, telemetry_period_ms, "
            "stats_interval_s, log_level, sim_realtime, sim_reply_latency_ms, sim_reply_timeout_ms, exit_when_done)\n");
  json calib = kCalibration;
  calib["scale"] = 2;
  EXPECT_EQ(joined(parse(json{{"calibration", calib}}).errors),
            "calibration.scale: unknown key (allowed: shelf_to_gantry, plane_axes, fixed_axis, fixed_m, rms_error_m, "
            "points)\n");
  EXPECT_EQ(joined(parse(json{{"cameras", {{"effector", {{"fsp", 15}}}}}}).errors),
            "cameras.effector.fsp: unknown key (allowed: backend, camera_id, replay_dir, width, height, fps, format, "
            "rotate_180)\n");
}

TEST_F(DaemonConfigTest, SectionsThatAreNotObjectsAreNamed) {
  EXPECT_EQ(joined(parse(json{{"link", 5}}).errors), "link: must be an object, got 5\n");
  EXPECT_EQ(joined(parse(json{{"run", "sim"}}).errors), "run: must be an object, got \"sim\"\n");
  EXPECT_EQ(joined(parse_daemon_config(json::array(), opts_).errors), "config: must be an object, got []\n");
}

TEST_F(DaemonConfigTest, MissingKeyIsAConfigErrorNamingTheKey) {
  opts_.psk_file.clear();
  ::unsetenv("GRASP_LINK_PSK");
  const auto r = parse(json::object());
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_EQ(r.errors[0].rfind("link.psk_hex: a pre-shared key is required", 0), 0u) << r.errors[0];
  EXPECT_TRUE(parse(json{{"link", {{"allow_unsigned", true}}}}).config);
}

TEST_F(DaemonConfigTest, FlagsOverrideTheFileAsRunDoes) {
  opts_.port = 7800;
  opts_.host = "127.0.0.1";
  opts_.backend = "sim";
  const auto r = parse(json{{"link", {{"port", 7700}, {"host", "10.0.0.2"}, {"psk_hex", "nothex"}}},
                            {"servo", {{"backend", "pca9685"}}}});
  ASSERT_TRUE(r.config) << joined(r.errors);  // --psk-file replaced the bad inline key
  EXPECT_EQ(r.config->link.port, 7800);
  EXPECT_EQ(r.config->link.host, "127.0.0.1");
  EXPECT_EQ(r.config->fw.servo.backend, grasp::app::ServoBackend::kSim);
}

TEST_F(DaemonConfigTest, HardwareBackendRefusesSimServos) {
  opts_.backend = "hardware";
  const auto r = parse(json{{"servo", {{"backend", "sim"}}}});
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_EQ(r.errors[0].rfind("servo.backend:", 0), 0u) << r.errors[0];
}

TEST_F(DaemonConfigTest, FileProblemsAreErrors) {
  opts_.config_path = (dir_.path() / "absent.json").string();
  EXPECT_EQ(joined(load_daemon_config(opts_).errors), "cannot read the file\n");
  opts_.config_path = write("broken.json", "{ nope").string();
  EXPECT_EQ(joined(load_daemon_config(opts_).errors), "not valid JSON\n");
  opts_.config_path = write("list.json", "[1, 2]").string();
  EXPECT_EQ(joined(load_daemon_config(opts_).errors), "must be a JSON object\n");
}

TEST_F(DaemonConfigTest, EffectiveConfigParsesBackToTheSameConfig) {
  const auto a = parse(json{{"link", {{"port", 7701}}},
                            {"run", {{"sim_seed", 3}}},
                            {"calibration", kCalibration},
                            {"loop", {{"rate_hz", 100}}}});
  ASSERT_TRUE(a.config) << joined(a.errors);
  const json effective = grasp::app::to_json(*a.config);
  EXPECT_FALSE(effective["link"].contains("psk_hex"));  // never the key material
  const auto b = parse(effective);
  ASSERT_TRUE(b.config) << joined(b.errors);
  EXPECT_EQ(grasp::app::to_json(*b.config), effective);
}
