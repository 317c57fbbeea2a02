// The daemon's whole config file through grasp::app::load_daemon_config, the one parser that
// `grasp-fw run`, `check-config` and `probe` share.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/app/daemon.hpp"
#include "grasp/control/config.hpp"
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

// The shipped /etc/grasp/firmware.json has neither calibration (they are made on the arm), so it
// runs the simulator but not the servos.
TEST_F(DaemonConfigTest, ShippedDeployConfigPassesForTheSimAndWaitsForCalibrationOnTheServos) {
  opts_.config_path = GRASP_DEPLOY_FIRMWARE_CONFIG;
  opts_.backend = "sim";
  const auto r = load_daemon_config(opts_);
  ASSERT_TRUE(r.config) << joined(r.errors);
  EXPECT_EQ(r.config->link.host, "192.168.1.10");
  EXPECT_EQ(r.config->link.psk.size(), 32u);
  EXPECT_EQ(r.config->run.stats_interval_s, 60);
  EXPECT_EQ(r.config->fw.servo.pca9685_channels, r.config->fw.control.arm.actuator_count);
  // The paper's two cameras: the PiCam v2 (imx219) on the effector, a USB webcam (external) on the
  // shelf, so the two can never resolve to the same device.
  EXPECT_EQ(r.config->fw.effector_camera.select.model, "imx219");
  EXPECT_EQ(r.config->fw.shelf_camera.select.location, grasp::hal::CameraLocation::kExternal);

  opts_.backend.clear();
  const auto hw = load_daemon_config(opts_);
  EXPECT_FALSE(hw.config);
  const std::string path = GRASP_DEPLOY_FIRMWARE_CONFIG;
  EXPECT_EQ(joined(hw.errors),
            "control.arm.actuators: missing: the servo calibration is required to drive the pca9685 servos (make it "
            "with: grasp-fw calibrate-servos " +
                path +
                " --merge)\n"
                "calibration: missing: the shelf calibration is required to drive the pca9685 servos (make it with: "
                "grasp-fw calibrate-shelf " +
                path + " --points POINTS --merge)\n");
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
            "run.backnd: unknown key (allowed: backend, sim_seed, telemetry_period_ms, stats_interval_s, log_level, "
            "sim_realtime, sim_reply_latency_ms, sim_reply_timeout_ms, exit_when_done, state_dir, "
            "pose_save_interval_ms, start_unknown_slew_fraction, shutdown_margin_ms, stop_timeout_ms, "
            "loop_stall_ms, sim_physics)\n");
  EXPECT_EQ(joined(parse(json{{"run", {{"sim_physics", "bullet"}}}}).errors),
            "run.sim_physics: 'bullet' is not one of kinematic, mujoco\n");
  json calib = kCalibration;
  calib["scale"] = 2;
  EXPECT_EQ(joined(parse(json{{"calibration", calib}}).errors),
            "calibration.scale: unknown key (allowed: shelf_to_gantry, plane_axes, fixed_axis, fixed_m, rms_error_m, "
            "points)\n");
  EXPECT_EQ(joined(parse(json{{"cameras", {{"effector", {{"fsp", 15}}}}}}).errors),
            "cameras.effector.fsp: unknown key (allowed: backend, camera_id, camera_model, camera_location, "
            "camera_index, replay_dir, width, height, fps, format, rotate_180)\n");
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

TEST_F(DaemonConfigTest, RealServosNeedBothCalibrationsAndTheMessageNamesTheCommand) {
  opts_.config_path = "/etc/grasp/firmware.json";
  const json actuators = {
      {"arm", {{"actuators", grasp::control::to_json(grasp::control::ControlConfig{})["arm"]["actuators"]}}}};
  const json servos = {{"backend", "gpiod"}};
  const auto none = parse(json{{"servo", servos}});
  ASSERT_EQ(none.errors.size(), 2u) << joined(none.errors);
  EXPECT_EQ(none.errors[0],
            "control.arm.actuators: missing: the servo calibration is required to drive the gpiod servos (make it "
            "with: grasp-fw calibrate-servos /etc/grasp/firmware.json --merge)");
  EXPECT_EQ(none.errors[1],
            "calibration: missing: the shelf calibration is required to drive the gpiod servos (make it with: "
            "grasp-fw calibrate-shelf /etc/grasp/firmware.json --points POINTS --merge)");
  const auto no_shelf = parse(json{{"servo", servos}, {"control", actuators}});
  ASSERT_EQ(no_shelf.errors.size(), 1u) << joined(no_shelf.errors);
  EXPECT_EQ(no_shelf.errors[0].rfind("calibration: missing: ", 0), 0u);
  const auto no_servo = parse(json{{"servo", servos}, {"calibration", kCalibration}});
  ASSERT_EQ(no_servo.errors.size(), 1u) << joined(no_servo.errors);
  EXPECT_EQ(no_servo.errors[0].rfind("control.arm.actuators: missing: ", 0), 0u);
  EXPECT_TRUE(parse(json{{"servo", servos}, {"control", actuators}, {"calibration", kCalibration}}).config);
  // run.backend "hardware" is the same check; the sim and replay backends run without calibrations.
  EXPECT_EQ(parse(json{{"run", {{"backend", "hardware"}}}, {"servo", servos}}).errors.size(), 2u);
  for (const char* backend : {"sim", "replay"}) {
    opts_.backend = backend;
    EXPECT_TRUE(parse(json{{"servo", servos}}).config) << backend;
  }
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

TEST_F(DaemonConfigTest, TheOldFixedShutdownTimeoutIsRefusedByName) {
  EXPECT_EQ(joined(parse(json{{"run", {{"shutdown_timeout_ms", 3000}}}}).errors),
            "run.shutdown_timeout_ms: no longer used: the shutdown budget is derived from the distance to the safe "
            "pose and the slew limits, plus run.shutdown_margin_ms; remove the key\n");
}

TEST_F(DaemonConfigTest, AWorstShutdownLongerThanTheStopTimeoutIsRefused) {
  // Default arm: 300 ticks (gantry z from the table to the safe height) = 6000 ms at 50 Hz.
  EXPECT_EQ(joined(parse(json{{"run", {{"stop_timeout_ms", 8000}}}}).errors),
            "run.stop_timeout_ms: the worst shutdown needs 9000 ms (6000 ms to the safe pose from the farthest joint "
            "position at the slew limits, + run.shutdown_margin_ms 1000 ms, + 2000 ms to stop), more than "
            "run.stop_timeout_ms 8000 ms; raise it together with TimeoutStopSec in grasp-fw.service, or raise the "
            "slew limits\n");
  EXPECT_TRUE(parse(json{{"run", {{"stop_timeout_ms", 9000}}}}).config);
  // A slower gantry makes the same timeout too short.
  json slow = {{"control", {{"arm", {{"joints", {{"gantry_z_m", {{"slew_per_tick", 0.0005}}}}}}}}}};
  const auto r = parse(slow);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].rfind("run.stop_timeout_ms: the worst shutdown needs 27000 ms (24000 ms", 0), 0u)
      << r.errors[0];
}

TEST_F(DaemonConfigTest, ALoopStallLimitShorterThanTwoTicksIsRefused) {
  EXPECT_EQ(joined(parse(json{{"run", {{"loop_stall_ms", 30}}}}).errors),
            "run.loop_stall_ms: must be 0 (off) or at least two loop periods (40 ms), got 30\n");
  EXPECT_TRUE(parse(json{{"run", {{"loop_stall_ms", 0}}}}).config);
}

TEST_F(DaemonConfigTest, TheShippedUnitsStopTimeoutIsTheDefaultAndItHasTheWatchdog) {
  std::ifstream in(GRASP_DEPLOY_FIRMWARE_UNIT);
  ASSERT_TRUE(in) << GRASP_DEPLOY_FIRMWARE_UNIT;
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  const auto has = [&](const std::string& l) { return std::find(lines.begin(), lines.end(), l) != lines.end(); };
  EXPECT_TRUE(has("TimeoutStopSec=" + std::to_string(grasp::app::RunSection{}.stop_timeout_ms / 1000)));
  EXPECT_TRUE(has("Type=notify"));
  EXPECT_TRUE(has("StateDirectory=grasp"));
  // The stall reaction (outputs off) must come before systemd kills the process.
  EXPECT_TRUE(has("WatchdogSec=2"));
  EXPECT_LT(grasp::app::RunSection{}.loop_stall_ms, 2'000);
}
