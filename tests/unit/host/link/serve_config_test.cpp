#include "grasp/host_link/serve_config.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "grasp/host_link/operator_client.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/fake_detector.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/test_task.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp::host_link {
namespace {

const std::string kHex = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

std::string error_of(const nlohmann::json& j) {
  auto r = parse_serve_config(j);
  return r.ok() ? std::string() : r.error().message;
}

TEST(ServeConfig, EveryKeyReadAndDefaultsKept) {
  auto r = parse_serve_config({{"log_level", "debug"},
                               {"link",
                                {{"psk_hex", kHex},
                                 {"port", 7800},
                                 {"max_sessions", 4},
                                 {"frame_timeout_ms", 500},
                                 {"io_threads", 3},
                                 {"detector_workers", 2}}},
                               {"similarity", {{"tau", 0.3}, {"normalization", "max_over_matched_pairs"}}},
                               {"task", {{"instruction", "put the red cups on the top shelf"}}},
                               {"planner", nlohmann::json::object()}});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->log_level, "debug");
  EXPECT_EQ(r->server.port, 7800);
  EXPECT_EQ(r->server.max_sessions, 4u);
  EXPECT_EQ(r->server.frame_timeout_ms, 500);
  EXPECT_EQ(r->server.io_threads, 3u);
  EXPECT_EQ(r->server.detector_workers, 2u);
  EXPECT_EQ(r->server.heartbeat.period_ms, 200);
  EXPECT_TRUE(r->server.psk.empty()) << "parsing reads no key; resolve_link_psk does";
  EXPECT_EQ(r->psk_source.hex, kHex);
  auto psk = resolve_link_psk("", nullptr, r->psk_source);
  ASSERT_TRUE(psk) << psk.error().message;
  EXPECT_EQ(psk->size(), 32u);
  EXPECT_DOUBLE_EQ(r->server.similarity.tau, 0.3);
  EXPECT_EQ(r->server.similarity.normalization, perception::Normalization::kMaxOverMatchedPairs);
  EXPECT_EQ(r->task_instruction, "put the red cups on the top shelf");
  EXPECT_EQ(r->detector, "embedded");
}

// The installed unit: the config names a key file the service's dynamic user cannot read, and
// the unit passes the credential with --psk-file. Parsing must not touch the named file, and
// the flag must win over it.
TEST(ServeConfig, PskFlagOverridesAConfigFileThatCannotBeRead) {
  testing::TempDir dir;
  const std::string credential = (dir.path() / "psk").string();
  testing::touch(credential, kHex + "\n");
  auto r = parse_serve_config({{"link", {{"psk_file", "/nonexistent/grasp/psk"}}}});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->psk_source.file, "/nonexistent/grasp/psk");

  auto from_flag = resolve_link_psk(credential, nullptr, r->psk_source);
  ASSERT_TRUE(from_flag) << from_flag.error().message;
  EXPECT_EQ(from_flag->size(), 32u);
  auto from_env = resolve_link_psk("", kHex.c_str(), r->psk_source);
  ASSERT_TRUE(from_env) << from_env.error().message;
  EXPECT_EQ(*from_env, *from_flag);

  auto from_config = resolve_link_psk("", "", r->psk_source);
  ASSERT_FALSE(from_config);
  EXPECT_EQ(from_config.error().message, "link.psk_file: cannot read \"/nonexistent/grasp/psk\"");
}

TEST(ServeConfig, PskFlagErrorsNameTheFlag) {
  auto r = resolve_link_psk("/nonexistent/credential", nullptr, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "--psk-file: cannot read \"/nonexistent/credential\"");
  EXPECT_EQ(error_of({{"link", {{"psk_hex", kHex}, {"psk_file", "/etc/grasp/psk"}}}}),
            "link.psk_hex: set either psk_hex or psk_file, not both");
}

TEST(ServeConfig, ErrorsNameTheKey) {
  EXPECT_EQ(error_of({{"lnk", 1}}),
            "lnk: unknown key (allowed: log_level, stats_interval_s, link, detector, gdino, kserve, similarity, "
            "task, planner)");
  EXPECT_EQ(error_of({{"link", {{"max_sessions", 0}}}}), "link.max_sessions: must be in [1, 1024], got 0");
  EXPECT_EQ(error_of({{"link", {{"psk_hex", kHex}, {"io_threads", 0}}}}), "link.io_threads: must be in [1, 64], got 0");
  EXPECT_EQ(error_of({{"link", {{"psk_hex", kHex}, {"detector_workers", 65}}}}),
            "link.detector_workers: must be in [1, 64], got 65");
  EXPECT_EQ(error_of({{"log_level", "loud"}}),
            "log_level: must be one of trace, debug, info, warn, error, critical, off, got \"loud\"");
  EXPECT_EQ(error_of({{"detector", "yolo"}}), "detector: must be one of embedded, gdino, kserve, got \"yolo\"");
  EXPECT_EQ(error_of({{"task", {{"planner", "oracle"}}}}), "task.planner: must be one of rules, llm, got \"oracle\"");
  EXPECT_EQ(error_of({{"similarity", {{"tau", 3}}}}), "similarity.tau: must be in [0, 1], got 3");
  EXPECT_EQ(error_of({{"similarity", {{"normalization", "max"}}}}),
            "similarity.normalization: must be one of divide_by_two, max_over_matched_pairs, got \"max\"");
}

TEST(ServeConfig, PerRobotKeyModesAreReadAndExcludeEachOther) {
  grasp::testing::TempDir dir;
  const std::string master = (dir.path() / "master.key").string();
  std::ofstream(master) << kHex << "\n";
  auto r =
      parse_serve_config({{"link", {{"master_key_file", master}, {"max_pending", 8}, {"max_pending_per_address", 2}}}});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->server.max_pending, 8u);
  EXPECT_EQ(r->server.max_pending_per_address, 2u);
  auto keys = resolve_link_keys({}, nullptr, r->psk_source);
  ASSERT_TRUE(keys) << keys.error().message;
  EXPECT_EQ(keys->ring.mode(), session::KeyRing::Mode::kMaster);
  EXPECT_TRUE(keys->psk.empty());
  const auto master_bytes = session::psk_from_hex("t", kHex).value();
  EXPECT_EQ(keys->ring.key_for(session::KeyScope::kRobot, "pi-1").value(),
            session::derive_robot_key(master_bytes, "pi-1").value());
  // The operator holds the derived operator key, never a robot's.
  EXPECT_EQ(resolve_operator_key({}, nullptr, r->psk_source).value(),
            session::derive_operator_key(master_bytes).value());
  // A flag picks its mode and replaces the config's key settings.
  auto shared = resolve_link_keys({master, "", "", ""}, nullptr, r->psk_source);
  ASSERT_TRUE(shared);
  EXPECT_TRUE(shared->ring.is_unsigned());
  EXPECT_EQ(shared->psk.size(), 32u);
  auto dir_mode = resolve_link_keys({"", dir.path().string(), "", master}, nullptr, {});
  ASSERT_TRUE(dir_mode);
  EXPECT_EQ(dir_mode->ring.mode(), session::KeyRing::Mode::kDirectory);
  EXPECT_EQ(dir_mode->ring.key_for(session::KeyScope::kOperator, "x").value(), master_bytes);
  EXPECT_FALSE(resolve_link_keys({master, "", master, ""}, nullptr, {}));
  EXPECT_EQ(error_of({{"link", {{"psk_file", master}, {"master_key_file", master}}}}),
            "link.master_key_file: set one of master_key_file, key_dir or psk_hex/psk_file");
  EXPECT_EQ(error_of({{"link", {{"psk_file", master}, {"operator_key_file", master}}}}),
            "link.operator_key_file: only with per-robot keys (key_dir or master_key_file)");
  EXPECT_EQ(error_of({{"link", {{"max_pending", 0}}}}), "link.max_pending: must be in [1, 4096], got 0");
}

// A loopback server with a fake detector, for the operator-client tests.
std::unique_ptr<Server> start_server(const std::vector<std::uint8_t>& psk) {
  ServerConfig cfg;
  cfg.bind_address = "127.0.0.1";
  cfg.port = 0;
  cfg.psk = psk;
  auto server =
      Server::create(cfg, []() -> Result<std::unique_ptr<perception::Detector>> {
        return std::unique_ptr<perception::Detector>(std::make_unique<grasp::testing::FakeDetector>(Box{}, nullptr));
      }).value();
  if (!server->start().ok()) return nullptr;
  return server;
}

TEST(OperatorClient, TaskReachesTheRobotThroughTheServer) {
  const std::vector<std::uint8_t> psk(32, 0x21);
  auto server = start_server(psk);
  ASSERT_NE(server, nullptr);
  grasp::testing::BlockingPeer robot;
  ASSERT_TRUE(robot.connect(server->port(), psk) && robot.handshake("pi-7"));
  ASSERT_TRUE(grasp::testing::wait_until([&] { return server->stats().sessions_up == 1; }));

  const proto::TaskMsg task = grasp::testing::red_objects_top_shelf_task(42, "sort");
  OperatorOptions o;
  o.port = server->port();
  o.robot = "pi-7";
  o.psk = psk;
  const Status sent = send_operator_task(o, task);
  ASSERT_TRUE(sent.ok()) << sent.error().describe();
  auto t = robot.recv_type(proto::MessageType::kTask);
  ASSERT_TRUE(t);
  EXPECT_EQ(proto::parse_task(t->payload)->task_id, 42u);

  o.robot = "pi-8";
  auto s = send_operator_task(o, task);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kNotFound);

  o.robot = "pi-7";
  o.psk = std::vector<std::uint8_t>(32, 0x22);  // wrong key: refused, robot gets nothing
  EXPECT_FALSE(send_operator_task(o, task).ok());
  EXPECT_FALSE(robot.recv_type(proto::MessageType::kTask, 200));
}

TEST(OperatorClient, NegotiatesPoly1305WithTheServerAndHmacWhenNotOffering) {
  const std::vector<std::uint8_t> psk(32, 0x31);
  auto server = start_server(psk);
  ASSERT_NE(server, nullptr);
  grasp::testing::BlockingPeer robot;
  ASSERT_TRUE(robot.connect(server->port(), psk) && robot.handshake("pi-9"));
  ASSERT_TRUE(grasp::testing::wait_until([&] { return server->stats().sessions_up == 1; }));

  OperatorOptions o;
  o.port = server->port();
  o.robot = "pi-9";
  o.psk = psk;
  proto::TagAlgorithm tag = proto::TagAlgorithm::kHmacSha256;
  const Status poly = send_operator_task(o, grasp::testing::red_objects_top_shelf_task(1, "sort"), &tag);
  ASSERT_TRUE(poly.ok()) << poly.error().describe();
  EXPECT_EQ(tag, proto::TagAlgorithm::kChaCha20Poly1305);
  ASSERT_TRUE(robot.recv_type(proto::MessageType::kTask));

  o.offer_poly1305 = false;
  const Status hmac = send_operator_task(o, grasp::testing::red_objects_top_shelf_task(2, "sort"), &tag);
  ASSERT_TRUE(hmac.ok()) << hmac.error().describe();
  EXPECT_EQ(tag, proto::TagAlgorithm::kHmacSha256);
  auto t = robot.recv_type(proto::MessageType::kTask);
  ASSERT_TRUE(t);
  EXPECT_EQ(proto::parse_task(t->payload)->task_id, 2u);
  EXPECT_EQ(server->stats().operator_tasks, 2u);
}

TEST(OperatorClient, NoServerIsAnErrorNotAHang) {
  OperatorOptions o;
  o.port = 1;  // nothing listens on port 1 of loopback
  o.robot = "pi";
  o.psk = std::vector<std::uint8_t>(32, 1);
  o.timeout_ms = 2000;
  proto::TaskMsg t;
  EXPECT_FALSE(send_operator_task(o, t).ok());
}

}  // namespace
}  // namespace grasp::host_link
