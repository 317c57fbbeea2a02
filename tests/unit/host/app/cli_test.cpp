// The grasp-host command line itself: version, help, and the usage errors CLI11 reports (exit 2).
#include <gtest/gtest.h>

#include "commands.hpp"
#include "run_cli.hpp"

namespace grasp::host {
namespace {

using grasp::testing::run_grasp_host;

TEST(GraspHostCli, VersionPrintsTheProgramNameAndExitsZero) {
  const auto r = run_grasp_host({"--version"});
  EXPECT_EQ(r.exit_code, kExitOk);
  EXPECT_EQ(r.out.rfind("grasp-host ", 0), 0u) << r.out;
}

TEST(GraspHostCli, HelpListsEveryVerbAndExitsZero) {
  const auto r = run_grasp_host({"--help"});
  EXPECT_EQ(r.exit_code, kExitOk);
  for (const char* verb : {"check-config", "detect", "plan", "replay", "serve", "task"})
    EXPECT_NE(r.out.find(verb), std::string::npos) << verb;
}

TEST(GraspHostCli, NoVerbIsAUsageError) {
  const auto r = run_grasp_host({});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("subcommand"), std::string::npos) << r.err;
}

TEST(GraspHostCli, UnknownVerbIsAUsageError) {
  const auto r = run_grasp_host({"fly"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("A subcommand is required"), std::string::npos) << r.err;
}

TEST(GraspHostCli, UnknownFlagIsAUsageErrorNamingIt) {
  const auto r = run_grasp_host({"plan", "put the blue objects on the top shelf", "--colour", "blue"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--colour"), std::string::npos) << r.err;
}

TEST(GraspHostCli, OutOfRangeValueIsAUsageErrorNamingTheFlag) {
  const auto r = run_grasp_host({"task", "put the blue objects on the top shelf", "--robot", "arm", "--port", "70000"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--port"), std::string::npos) << r.err;
}

TEST(GraspHostCli, ValueOutsideTheChoicesIsAUsageErrorNamingTheFlag) {
  const auto r = run_grasp_host({"plan", "put the blue objects on the top shelf", "--planner", "oracle"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--planner"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace grasp::host
