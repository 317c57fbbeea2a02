#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "grasp/planner/rule_compiler.hpp"
#include "grasp/planner/validate.hpp"

namespace grasp::planner {
namespace {

using nlohmann::json;

json paper_goal_json() {
  auto g =
      compile_instruction("Place all the blue objects on the top shelf and the metal things on the bottom two shelves",
                          default_workspace());
  EXPECT_TRUE(g.ok());
  return to_json(*g);
}

TEST(SchemaCheck, EmbeddedSchemaIsTheStrictGoalSchema) {
  const json& s = goal_schema();
  EXPECT_EQ(s["type"], "object");
  EXPECT_EQ(s["additionalProperties"], false);
  EXPECT_TRUE(s.contains("$defs"));
}

TEST(SchemaCheck, AcceptsSerializerOutput) { EXPECT_TRUE(check_schema(goal_schema(), paper_goal_json()).ok()); }

TEST(SchemaCheck, NamesMissingField) {
  json j = paper_goal_json();
  j["groups"][0]["region"].erase("bounds");
  auto st = check_schema(goal_schema(), j);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, "groups[0].region.bounds: missing");
}

TEST(SchemaCheck, NamesWrongTypeInsideArrays) {
  json j = paper_goal_json();
  j["groups"][1]["region"]["boxes"][1][0] = "0.5";
  auto st = check_schema(goal_schema(), j);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, "groups[1].region.boxes[1][0]: must be of type \"number\", got string");
}

TEST(SchemaCheck, RejectsTopLevelArray) {
  auto st = check_schema(goal_schema(), json::array());
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("reply: must be of type \"object\""), std::string::npos);
}

TEST(ValidateGoal, RejectsEmptyGroups) {
  GoalState g{"x", default_workspace(), {}};
  auto st = validate_goal(g, default_workspace());
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("at least one group"), std::string::npos);
}

TEST(ValidateGoal, RejectsRepeatedQuery) {
  auto g = goal_state_from_json(paper_goal_json());
  ASSERT_TRUE(g.ok());
  g->groups[1].query = g->groups[0].query;
  auto st = validate_goal(*g, default_workspace());
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("groups[1].query"), std::string::npos);
}

TEST(ValidateGoal, RejectsBoxCentreOutsideBounds) {
  auto g = goal_state_from_json(paper_goal_json());
  ASSERT_TRUE(g.ok());
  g->groups[0].region.boxes[0] = Box{0.5, 0.8, 0.2, 0.1};  // bottom shelf, but phi says top
  auto st = validate_goal(*g, default_workspace());
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("groups[0].region.boxes[0]: centre"), std::string::npos);
}

TEST(GoalFromReply, ReplacesInstructionAndWorkspaceWithOurs) {
  json j = paper_goal_json();
  j["instruction"] = "paraphrase";
  j["workspace"]["margin"] = 0.19;
  auto g = goal_from_reply(j.dump(), "original", default_workspace());
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->instruction, "original");
  EXPECT_EQ(g->workspace, default_workspace());
}

TEST(GoalFromReply, QuotesTheStartOfNonJson) {
  auto g = goal_from_reply("I think the blue ones go on top", "x", default_workspace());
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kBadJson);
  EXPECT_NE(g.error().message.find("I think the blue ones"), std::string::npos);
}

}  // namespace
}  // namespace grasp::planner
