#include "grasp/app/pose_store.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "grasp/control/config.hpp"
#include "grasp/testing/temp_dir.hpp"

using namespace grasp::app;
namespace control = grasp::control;
using grasp::ErrorCode;
using grasp::testing::TempDir;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

control::JointVector a_pose() {
  control::JointVector q;
  q << 10.0, -20.0, 5.0, 0.1, 0.5, 0.05, 1.0;
  return q;
}

struct PoseStore : ::testing::Test {
  TempDir dir;
  std::filesystem::path file = dir.path() / "pose.json";
  control::ArmModel arm{control::default_arm_config()};
  void write(const std::string& text) { std::ofstream(file) << text; }
};

}  // namespace

TEST_F(PoseStore, ASavedPoseReadsBackExactly) {
  ASSERT_TRUE(save_pose(file, a_pose()).ok());
  auto q = load_pose(file, arm);
  ASSERT_TRUE(q.ok()) << q.error().describe();
  EXPECT_EQ(*q, a_pose());
}

TEST_F(PoseStore, TheWriteIsAtomicAndLeavesNoTemporaryFile) {
  ASSERT_TRUE(save_pose(file, arm.home_pose()).ok());
  ASSERT_TRUE(save_pose(file, a_pose()).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "pose.json.tmp"));
  EXPECT_EQ(slurp(file), pose_to_json(a_pose()));
}

TEST_F(PoseStore, AFailedWriteLeavesTheOldFileAsItWas) {
  ASSERT_TRUE(save_pose(file, a_pose()).ok());
  const std::string before = slurp(file);
  std::filesystem::create_directory(dir.path() / "pose.json.tmp");  // the temporary cannot be opened
  const auto s = save_pose(file, arm.home_pose());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("pose.json.tmp: open"), std::string::npos) << s.error().message;
  EXPECT_EQ(slurp(file), before);
}

TEST_F(PoseStore, ALeftoverTemporaryFromACrashDoesNotMatter) {
  ASSERT_TRUE(save_pose(file, a_pose()).ok());
  std::ofstream(dir.path() / "pose.json.tmp") << "{\"format\": \"grasp-fw po";  // torn by a power cut
  auto q = load_pose(file, arm);
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(*q, a_pose());
  ASSERT_TRUE(save_pose(file, arm.home_pose()).ok());
  EXPECT_EQ(*load_pose(file, arm), arm.home_pose());
}

TEST_F(PoseStore, NoFileIsNotFound) {
  auto q = load_pose(file, arm);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(q.error().message, file.string() + ": no saved pose");
}

TEST_F(PoseStore, CorruptFilesAreNamedWithWhatIsWrong) {
  const std::string f = file.string();
  const auto error_for = [&](const std::string& text) {
    write(text);
    auto q = load_pose(file, arm);
    EXPECT_FALSE(q.ok());
    EXPECT_NE(q.error().code, ErrorCode::kNotFound);
    return q.error().message;
  };
  EXPECT_EQ(error_for(""), f + ": corrupt: not a JSON object");
  EXPECT_EQ(error_for("{\"format\": \"grasp-fw pose\", \"vers"), f + ": corrupt: not a JSON object");
  EXPECT_EQ(error_for("{\"format\": \"other\"}"), f + ": corrupt: format is not \"grasp-fw pose\"");
  EXPECT_EQ(error_for("{\"format\": \"grasp-fw pose\", \"version\": 2, \"joints\": {}}"),
            f + ": unsupported version (this build reads version 1)");
  EXPECT_EQ(error_for("{\"format\": \"grasp-fw pose\", \"version\": 1}"), f + ": corrupt: no \"joints\" object");
  std::string text = pose_to_json(a_pose());
  text.replace(text.find("\"claw\""), 6, "\"clow\"");
  EXPECT_EQ(error_for(text), f + ": corrupt: joints.claw missing");
  control::JointVector far = a_pose();
  far[control::idx(control::Joint::kGantryZ)] = 2.0;
  EXPECT_EQ(error_for(pose_to_json(far)),
            f + ": joints.gantry_z_m = 2 is outside its limits [0, 0.75] (was the arm's config changed?)");
}

TEST(StateDir, ConfiguredThenSystemdsStateDirectoryThenTheDefault) {
  ::setenv("STATE_DIRECTORY", "/run/a:/run/b", 1);
  EXPECT_EQ(resolve_state_dir("/srv/grasp"), "/srv/grasp");
  EXPECT_EQ(resolve_state_dir(""), "/run/a");
  ::unsetenv("STATE_DIRECTORY");
  EXPECT_EQ(resolve_state_dir(""), "/var/lib/grasp");
}
