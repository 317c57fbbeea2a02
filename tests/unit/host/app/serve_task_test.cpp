// grasp-host serve as a child process on 127.0.0.1 (it runs until a signal), and grasp-host task
// in-process against it, with a scripted robot (grasp::testing::BlockingPeer) connected to the
// server. Every wait is bounded; a serve still running when a test ends is killed and reaped.
#include <gtest/gtest.h>
#include <signal.h>

#include <unistd.h>

#include <future>
#include <string>
#include <vector>

#include "commands.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/child_process.hpp"
#include "grasp/testing/socket.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/wait.hpp"
#include "run_cli.hpp"

namespace grasp::host {
namespace {

using grasp::testing::BlockingPeer;
using grasp::testing::ChildProcess;
using grasp::testing::run_grasp_host;
using grasp::testing::run_process;
using grasp::testing::TempDir;
using grasp::testing::touch;
using grasp::testing::wait_until;

constexpr const char* kPskHex = "5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a5a";
const std::vector<std::uint8_t> kPsk(32, 0x5a);
constexpr int kProcessTimeoutMs = 20'000;  // a failure bound for one serve start or stop

// The key comes from files and flags only: a GRASP_LINK_PSK in the caller's shell must not leak in.
class ServeTask : public ::testing::Test {
 protected:
  void SetUp() override {
#ifdef GRASP_HOST_BIN
    bin_ = GRASP_HOST_BIN;
#endif
    ::unsetenv("GRASP_LINK_PSK");
    psk_file_ = (dir_.path() / "psk").string();
    touch(psk_file_, std::string(kPskHex) + "\n");
  }
  // A serve run expected to end by itself (an error before it listens).
  grasp::testing::ProcessResult serve(std::vector<std::string> args) {
    args.insert(args.begin(), {bin_, "serve"});
    return run_process(args, dir_.path() / "serve.log", kProcessTimeoutMs);
  }
  std::string bin_;  // empty: no native grasp-host to run (cross build)
  std::string psk_file_;
  TempDir dir_;
};

// serve's flag and config errors return before it listens, so they run in-process.
TEST_F(ServeTask, ServeWithoutAKeyIsAUsageErrorThatSaysHowToMakeOne) {
  const auto r = run_grasp_host({"serve", "--bind", "127.0.0.1", "--port", "0"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host serve: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("grasp-host keys new"), std::string::npos) << r.err;
}

TEST_F(ServeTask, ServeWithAnUnknownConfigKeyIsAUsageErrorNamingTheKey) {
  const auto cfg = dir_.path() / "host.json";
  touch(cfg, R"({"link": {"prot": 7700}})");
  const auto r = run_grasp_host({"serve", "--config", cfg.string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host serve: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("link.prot"), std::string::npos) << r.err;
}

TEST_F(ServeTask, ServeWithAMissingConfigFileIsAUsageErrorNamingThePath) {
  const auto cfg = (dir_.path() / "absent.json").string();
  const auto r = run_grasp_host({"serve", "--config", cfg});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find(cfg), std::string::npos) << r.err;
}

TEST_F(ServeTask, ServeExitAfterTaskWithoutATaskIsAUsageError) {
  const auto r =
      run_grasp_host({"serve", "--bind", "127.0.0.1", "--port", "0", "--psk-file", psk_file_, "--exit-after-task"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--report, --exit-after-task and --progress need --task"), std::string::npos) << r.err;
}

TEST_F(ServeTask, ServeWithAnUnplannableTaskIsARuntimeError) {
  const auto r =
      run_grasp_host({"serve", "--bind", "127.0.0.1", "--port", "0", "--psk-file", psk_file_, "--task", "hello"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host serve: --task: "), std::string::npos) << r.err;
}

TEST_F(ServeTask, TaskWithoutAKeyIsAUsageError) {
  const auto r = run_grasp_host({"task", "put the blue objects on the top shelf", "--robot", "arm", "--port", "1"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host task: no operator key"), std::string::npos) << r.err;
}

TEST_F(ServeTask, TaskWithAnUnreadableKeyFileIsAUsageError) {
  const auto missing = (dir_.path() / "absent.psk").string();
  const auto r = run_grasp_host(
      {"task", "put the blue objects on the top shelf", "--robot", "arm", "--port", "1", "--psk-file", missing});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host task: "), std::string::npos) << r.err;
}

TEST_F(ServeTask, TaskWithNoServerListeningIsARuntimeError) {
  const int probe = grasp::testing::listen_loopback(0);
  ASSERT_GE(probe, 0);
  const auto port = std::to_string(grasp::testing::local_port(probe));
  ::close(probe);  // nobody listens there now
  const auto r = run_grasp_host({"task", "put the blue objects on the top shelf", "--robot", "arm", "--port", port,
                                 "--psk-file", psk_file_, "--timeout-ms", "3000"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host task: "), std::string::npos) << r.err;
}

// These two start the built grasp-host as a child process, so they exist only where it can be run
// directly (native builds); a cross build compiles them out rather than skipping at run time.
#ifdef GRASP_HOST_BIN
TEST_F(ServeTask, ServeOnAPortInUseIsARuntimeError) {
  const int taken = grasp::testing::listen_loopback(0);
  ASSERT_GE(taken, 0);
  const auto port = std::to_string(grasp::testing::local_port(taken));
  const auto r = serve({"--bind", "127.0.0.1", "--port", port, "--psk-file", psk_file_});
  ::close(taken);
  ASSERT_TRUE(r.exit_code) << "serve did not exit: " << r.output;
  EXPECT_EQ(*r.exit_code, kExitError) << r.output;
  EXPECT_NE(r.output.find("grasp-host serve: "), std::string::npos) << r.output;
}

TEST_F(ServeTask, TaskReachesTheConnectedRobotAndServeStopsOnSigterm) {
  const auto port_file = dir_.path() / "port";
  ChildProcess serve({bin_, "serve", "--bind", "127.0.0.1", "--port", "0", "--port-file", port_file.string(),
                      "--psk-file", psk_file_, "--log-level", "info"},
                     dir_.path() / "serve.log");
  ASSERT_TRUE(serve.started());
  ASSERT_TRUE(wait_until([&] { return !grasp::testing::read_text(port_file).empty(); }, kProcessTimeoutMs))
      << serve.log();
  const std::string port = grasp::testing::read_text(port_file);
  const auto port_number = static_cast<std::uint16_t>(std::stoi(port));
  EXPECT_GT(port_number, 0);

  BlockingPeer robot;
  ASSERT_TRUE(robot.connect(port_number, kPsk));
  ASSERT_TRUE(robot.handshake("arm-7"));
  // The robot's own thread answers the server's heartbeats (it drops a robot silent for 600 ms)
  // until the task arrives.
  // (An early failed assertion waits for it in the future's destructor: bounded by the timeout.)
  auto task_received =
      std::async(std::launch::async, [&] { return robot.recv_type(proto::MessageType::kTask, kProcessTimeoutMs); });
  // The server logs the robot once its session is up; a task sent earlier would find no robot.
  ASSERT_TRUE(wait_until([&] { return serve.log().find("'arm-7' connected") != std::string::npos; }, 10'000))
      << serve.log();

  const auto sent = run_grasp_host(
      {"task", "put the red objects on the bottom shelf", "--robot", "arm-7", "--port", port, "--psk-file", psk_file_});
  ASSERT_EQ(sent.exit_code, kExitOk) << sent.err;
  EXPECT_NE(sent.out.find("sent to robot 'arm-7'"), std::string::npos) << sent.out;
  const auto raw = task_received.get();
  ASSERT_TRUE(raw) << serve.log();
  auto task = proto::parse_task(raw->payload);
  ASSERT_TRUE(task);
  EXPECT_EQ(task->goal.instruction, "put the red objects on the bottom shelf");
  ASSERT_EQ(task->goal.groups.size(), 1u);
  EXPECT_EQ(task->goal.groups[0].query, "red objects");

  const auto refused = run_grasp_host({"task", "put the red objects on the bottom shelf", "--robot", "nobody", "--port",
                                       port, "--psk-file", psk_file_});
  EXPECT_EQ(refused.exit_code, kExitError);
  EXPECT_NE(refused.err.find("nobody"), std::string::npos) << refused.err;

  serve.signal(SIGTERM);
  const auto rc = serve.wait(kProcessTimeoutMs);
  ASSERT_TRUE(rc) << "serve did not stop on SIGTERM: " << serve.log();
  EXPECT_EQ(*rc, kExitOk) << serve.log();
}

#endif  // GRASP_HOST_BIN

}  // namespace
}  // namespace grasp::host
