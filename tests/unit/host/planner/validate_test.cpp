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

TEST(Utf8Prefix, NeverCutsAMultiByteSequence) {
  EXPECT_EQ(utf8_prefix("abc", 10), "abc");
  EXPECT_EQ(utf8_prefix("abcdef", 3), "abc");
  EXPECT_EQ(utf8_prefix("ab\xC3\xA9", 3), "ab");    // 2-byte é cut after its lead byte
  EXPECT_EQ(utf8_prefix("a\xE2\x82\xAC", 3), "a");  // 3-byte euro sign
  EXPECT_EQ(utf8_prefix("a\xF0\x9F\x98\x80"
                        "b",
                        4),
            "a");  // 4-byte emoji
  EXPECT_EQ(utf8_prefix("a\xF0\x9F\x98\x80"
                        "b",
                        5),
            "a\xF0\x9F\x98\x80");
}

TEST(Utf8Excerpt, ReplacesInvalidBytesAndNeverCutsACharacter) {
  EXPECT_EQ(utf8_excerpt("abc", 10), "abc");
  EXPECT_EQ(utf8_excerpt("ab\xC3\xA9", 3), "ab");      // é would not fit whole
  EXPECT_EQ(utf8_excerpt("a\xFF\xFE" "b", 10), "a??b");   // bytes that start no character
  EXPECT_EQ(utf8_excerpt("a\xC3", 10), "a?");          // a lead byte without its tail
  EXPECT_EQ(utf8_excerpt("\xED\xA0\x80", 10), "???");  // a UTF-16 surrogate
  EXPECT_EQ(utf8_excerpt("\xE4\xB8\xAD\xF0\x9F\x98\x80", 7), "\xE4\xB8\xAD\xF0\x9F\x98\x80");
}

TEST(JsonNestingDepth, CountsArraysAndObjectsButNotBracketsInStrings) {
  EXPECT_EQ(json_nesting_depth("{}"), 1u);
  EXPECT_EQ(json_nesting_depth(R"({"a": [[1], {"b": []}]})"), 4u);
  EXPECT_EQ(json_nesting_depth(R"({"a": "[[[[\"]]]"})"), 1u);
  EXPECT_EQ(json_nesting_depth("prose, no JSON"), 0u);
}

TEST(GoalFromReply, RefusesADeeplyNestedOrOversizedReplyWithoutParsingIt) {
  const std::string deep = std::string(kMaxReplyDepth + 1, '[') + std::string(kMaxReplyDepth + 1, ']');
  auto d = goal_from_reply(deep, "put the cups on the top shelf", default_workspace());
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(d.error().message.find("nests 33 deep: at most 32"), std::string::npos) << d.error().message;
  const std::string big(kMaxReplyContentBytes + 1, ' ');
  auto b = goal_from_reply(big, "put the cups on the top shelf", default_workspace());
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code, ErrorCode::kTooLarge);
}

}  // namespace
}  // namespace grasp::planner
