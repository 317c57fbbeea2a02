// grasp-host plan: the goal state in words or as JSON, the picture, and its config errors.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "run_cli.hpp"

namespace grasp::host {
namespace {

using grasp::testing::run_grasp_host;
using grasp::testing::TempDir;
using grasp::testing::touch;

constexpr const char* kInstruction = "put the blue objects on the top shelf";

// The LLM planner reads these; the tests must not depend on the caller's shell.
class Plan : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : {"OPENAI_API_KEY", "GRASP_LLM_URL", "GRASP_LLM_MODEL"}) ::unsetenv(v);
  }
  TempDir dir_;
};

TEST_F(Plan, JsonPrintsOnlyAGoalStateThatReadsBack) {
  const auto r = run_grasp_host({"plan", kInstruction, "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_EQ(r.err, "");
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << r.out;
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j.contains("instruction") && j.contains("workspace") && j.contains("groups")) << j.dump();
  auto goal = goal_state_from_json(j);
  ASSERT_TRUE(goal.ok()) << goal.error().message;
  EXPECT_EQ(goal->instruction, kInstruction);
  ASSERT_EQ(goal->groups.size(), 1u);
  EXPECT_EQ(goal->groups[0].query, "blue objects");
  EXPECT_EQ(goal->groups[0].region.name, "top shelf");
  EXPECT_FALSE(goal->groups[0].region.boxes.empty());
}

TEST_F(Plan, WordsNameThePlannerTheQueriesAndTheRegions) {
  const auto r = run_grasp_host({"plan", kInstruction});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("planner: rules"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("detector queries: \"blue objects\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("top shelf"), std::string::npos) << r.out;
}

TEST_F(Plan, PngWritesTheGoalPicture) {
  const auto png = dir_.path() / "goal.png";
  const auto r = run_grasp_host({"plan", kInstruction, "--png", png.string()});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("picture: " + png.string()), std::string::npos) << r.out;
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, sizeof magic);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

TEST_F(Plan, MissingConfigFileIsAUsageErrorNamingThePath) {
  const auto path = (dir_.path() / "absent.json").string();
  const auto r = run_grasp_host({"plan", kInstruction, "--config", path});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host plan: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(Plan, ConfigThatIsNotJsonIsAUsageError) {
  const auto path = dir_.path() / "broken.json";
  touch(path, "{\"workspace\": ");
  const auto r = run_grasp_host({"plan", kInstruction, "--config", path.string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find(path.string()), std::string::npos) << r.err;
}

TEST_F(Plan, ConfigWithAnUnknownKeyIsAUsageErrorNamingTheKey) {
  const auto path = dir_.path() / "typo.json";
  touch(path, R"({"wokrspace": {}})");
  const auto r = run_grasp_host({"plan", kInstruction, "--config", path.string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("wokrspace"), std::string::npos) << r.err;
}

TEST_F(Plan, LlmWithoutAKeyForOpenAiIsAUsageError) {
  const auto r = run_grasp_host({"plan", kInstruction, "--planner", "llm"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("OPENAI_API_KEY is not set"), std::string::npos) << r.err;
}

TEST_F(Plan, MissingBackgroundIsAUsageErrorNamingTheFlag) {
  const auto r = run_grasp_host({"plan", kInstruction, "--png", (dir_.path() / "g.png").string(), "--background",
                                 (dir_.path() / "absent.jpg").string()});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("--background"), std::string::npos) << r.err;
}

TEST_F(Plan, InstructionWithoutObjectsIsARuntimeError) {
  const auto r = run_grasp_host({"plan", "hello"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host plan: "), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

// The paper's own objects (Table I) and the issue's examples: the rule compiler passes the
// object words through as one detector query each.
struct OpenVocabularyCase {
  const char* instruction;
  std::vector<std::string> queries;
};

class PlanRulesOpenVocabulary : public ::testing::TestWithParam<OpenVocabularyCase> {
 protected:
  void SetUp() override {
    for (const char* v : {"OPENAI_API_KEY", "GRASP_LLM_URL", "GRASP_LLM_MODEL"}) ::unsetenv(v);
  }
};

TEST_P(PlanRulesOpenVocabulary, PrintsOneQueryPerObjectAsSaid) {
  const auto& c = GetParam();
  const auto r = run_grasp_host({"plan", "--planner", "rules", c.instruction, "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << c.instruction << "\n" << r.err;
  auto goal = goal_state_from_json(nlohmann::json::parse(r.out));
  ASSERT_TRUE(goal.ok()) << goal.error().message;
  std::vector<std::string> queries;
  for (const auto& g : goal->groups) queries.push_back(g.query);
  EXPECT_EQ(queries, c.queries) << c.instruction;
}

INSTANTIATE_TEST_SUITE_P(
    IssueExamples, PlanRulesOpenVocabulary,
    ::testing::Values(OpenVocabularyCase{"The magenta markers belong on the top shelf", {"magenta markers"}},
                      OpenVocabularyCase{"Put the lime green scissors on the bottom shelf", {"lime green scissors"}},
                      OpenVocabularyCase{"Put the bubble wrap on the middle shelf", {"bubble wrap"}},
                      OpenVocabularyCase{"Put the letter T on the left", {"letter T"}},
                      OpenVocabularyCase{"Put the shiny metal spoon on the top shelf", {"shiny metal spoon"}},
                      OpenVocabularyCase{"Put the black and yellow screwdriver on the top shelf and the pink bottle "
                                         "on the bottom shelf",
                                         {"black and yellow screwdriver", "pink bottle"}}));

TEST_F(Plan, RulesWithoutADestinationIsARuntimeErrorNamingIt) {
  const auto r = run_grasp_host({"plan", "--planner", "rules", "Put the magenta markers"});
  EXPECT_EQ(r.exit_code, kExitError);
  EXPECT_NE(r.err.find("grasp-host plan: no destination: say where the magenta markers go"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(Plan, LlmWithoutAKeyFallsBackToRulesWhenAskedTo) {
  const auto r = run_grasp_host({"plan", kInstruction, "--planner", "llm", "--fallback", "rules"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_NE(r.err.find("LLM not usable (OPENAI_API_KEY is not set"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("planner: rules"), std::string::npos) << r.out;
}

TEST_F(Plan, LlmWithAKeyOverPlainHttpToAnotherHostIsAUsageError) {
  ::setenv("GRASP_LLM_URL", "http://192.0.2.7:8080", 1);
  ::setenv("OPENAI_API_KEY", "sk-not-to-leak", 1);
  const auto r = run_grasp_host({"plan", kInstruction, "--planner", "llm"});
  ::unsetenv("GRASP_LLM_URL");
  ::unsetenv("OPENAI_API_KEY");
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("refusing to send the API key in clear text to 192.0.2.7"), std::string::npos) << r.err;
}

TEST(RunVerb, TurnsAnExceptionIntoANamedRuntimeError) {
  ::testing::internal::CaptureStderr();
  const int rc = run_verb("plan", []() -> int { throw std::runtime_error("[json.exception.type_error.316] boom"); });
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, kExitError);
  EXPECT_NE(err.find("grasp-host plan: internal error: [json.exception.type_error.316] boom"), std::string::npos)
      << err;
  EXPECT_EQ(run_verb("plan", [] { return kExitOk; }), kExitOk);
}

}  // namespace
}  // namespace grasp::host
