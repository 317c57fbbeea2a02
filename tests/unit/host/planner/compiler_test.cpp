// The embedded rule compiler, table-driven: each instruction with its expected groups,
// detector queries and regions. Regions are given as shelves + column and checked against
// the workspace geometry, so the table says what a place means, not its numbers.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler_cases.hpp"
#include "expected_places.hpp"
#include "grasp/planner/rule_compiler.hpp"
#include "grasp/planner/validate.hpp"
#include "grasp/planner/workspace.hpp"

namespace grasp::planner {
namespace cases {
void PrintTo(const Case& c, std::ostream* os) { *os << '"' << c.instruction << '"'; }
void PrintTo(const Refusal& r, std::ostream* os) { *os << '"' << r.instruction << '"'; }
}  // namespace cases
namespace {

using namespace cases;

class CompilerTable : public ::testing::TestWithParam<Case> {};

TEST_P(CompilerTable, CompilesToExpectedGroupsQueriesAndRegions) {
  const Case& c = GetParam();
  const WorkspaceLayout w = default_workspace();
  auto goal = compile_instruction(c.instruction, w);
  ASSERT_TRUE(goal.ok()) << c.instruction << "\n  " << goal.error().describe();
  ASSERT_EQ(goal->groups.size(), c.groups.size()) << c.instruction;
  for (std::size_t i = 0; i < c.groups.size(); ++i) {
    const Group& g = goal->groups[i];
    const ExpectGroup& e = c.groups[i];
    EXPECT_EQ(g.query, e.query) << c.instruction;
    const Region want = make_region(w, places_of(e.where));
    EXPECT_EQ(g.region.boxes, want.boxes) << c.instruction << ": " << e.query << " in " << g.region.name;
    EXPECT_EQ(g.region.bounds, want.bounds) << c.instruction << ": " << e.query << " in " << g.region.name;
    EXPECT_EQ(g.exclude, e.exclude) << c.instruction << ": " << e.query;
    EXPECT_FALSE(g.region.name.empty());
  }
  EXPECT_EQ(goal->instruction, c.instruction);
  // What the compiler emits must pass the same checks an LLM reply does.
  EXPECT_TRUE(check_schema(goal_schema(), to_json(*goal)).ok());
  EXPECT_TRUE(goal_state_from_json(to_json(*goal)).ok());
  auto v = validate_goal(*goal, w);
  EXPECT_TRUE(v.ok()) << (v.ok() ? "" : v.error().message);
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string name = std::to_string(info.index) + "_" + info.param.category;
  for (auto& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Instructions, CompilerTable, ::testing::ValuesIn(kCases), case_name);

TEST(CompilerTableCoverage, HasAtLeastTenInstructionsPerPaperCategory) {
  for (const char* cat : {"cross", "triple", "three-way", "overlap"}) {
    const auto n =
        std::count_if(kCases.begin(), kCases.end(), [&](const Case& c) { return std::string(c.category) == cat; });
    EXPECT_GE(n, 10) << cat;
  }
  EXPECT_GE(kCases.size() + kRefusals.size(), 60u);
}

class CompilerRefusals : public ::testing::TestWithParam<Refusal> {};

TEST_P(CompilerRefusals, RefusesNamingWhatItDidNotUnderstand) {
  auto goal = compile_instruction(GetParam().instruction, default_workspace());
  ASSERT_FALSE(goal.ok()) << GetParam().instruction << " compiled to " << to_json(*goal).dump();
  EXPECT_EQ(goal.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(goal.error().message.find(GetParam().message_part), std::string::npos)
      << GetParam().instruction << "\n  got: " << goal.error().message;
}

INSTANTIATE_TEST_SUITE_P(Instructions, CompilerRefusals, ::testing::ValuesIn(kRefusals));

TEST(Compiler, PaperExampleQueriesAndBands) {
  const WorkspaceLayout w = default_workspace();
  auto goal = compile_instruction(
      "Place all the blue objects on the top shelf and the metal things on the bottom two shelves", w);
  ASSERT_TRUE(goal.ok());
  ASSERT_EQ(goal->groups.size(), 2u);
  const auto& blue = goal->groups[0];
  const auto& metal = goal->groups[1];
  EXPECT_EQ(blue.query, "blue objects");
  EXPECT_EQ(metal.query, "metal things");
  EXPECT_EQ(blue.attributes.colours, std::vector<std::string>{"blue"});
  EXPECT_EQ(metal.attributes.materials, std::vector<std::string>{"metal"});
  // phi(blue) = {y <= tau1}, phi(metal) = {y >= tau2} with the band edges as thresholds.
  EXPECT_DOUBLE_EQ(blue.region.bounds.y_min, w.shelves[0].y_min);
  EXPECT_DOUBLE_EQ(blue.region.bounds.y_max, w.shelves[0].y_max);
  EXPECT_DOUBLE_EQ(metal.region.bounds.y_min, w.shelves[1].y_min);
  EXPECT_DOUBLE_EQ(metal.region.bounds.y_max, w.shelves[2].y_max);
  ASSERT_EQ(metal.region.boxes.size(), 2u);
  EXPECT_GT(metal.region.boxes[0].cy, w.shelves[1].y_min);
  EXPECT_LT(metal.region.boxes[0].cy, w.shelves[1].y_max);
  EXPECT_GT(metal.region.boxes[1].cy, w.shelves[2].y_min);
  EXPECT_EQ(blue.region.name, "top shelf");
  EXPECT_EQ(metal.region.name, "bottom two shelves");
}

TEST(Compiler, TripleAttributesLandInTheirKinds) {
  auto goal = compile_instruction("Put the small red plastic cups on the top shelf", default_workspace());
  ASSERT_TRUE(goal.ok());
  const Attributes& a = goal->groups.at(0).attributes;
  EXPECT_EQ(a.sizes, std::vector<std::string>{"small"});
  EXPECT_EQ(a.colours, std::vector<std::string>{"red"});
  EXPECT_EQ(a.materials, std::vector<std::string>{"plastic"});
  EXPECT_EQ(a.categories, std::vector<std::string>{"cup"});
  EXPECT_TRUE(a.shapes.empty());
}

TEST(Compiler, CanonicalizesSynonymsInAttributesButKeepsTheWordsInTheQuery) {
  auto goal = compile_instruction("Put the tiny grey metallic knives on the top shelf", default_workspace());
  ASSERT_TRUE(goal.ok()) << goal.error().message;
  const Group& g = goal->groups.at(0);
  EXPECT_EQ(g.query, "tiny grey metallic knives");
  EXPECT_EQ(g.attributes.sizes, std::vector<std::string>{"small"});
  EXPECT_EQ(g.attributes.materials, std::vector<std::string>{"metal"});
  EXPECT_EQ(g.attributes.categories, std::vector<std::string>{"knife"});
}

TEST(Compiler, ExactHalvesLayoutWidensLeftAndRight) {
  WorkspaceLayout w = default_workspace();
  auto excl = compile_instruction("Put the cups on the left", w);
  w.exact_halves = true;
  auto halves = compile_instruction("Put the cups on the left", w);
  ASSERT_TRUE(excl.ok());
  ASSERT_TRUE(halves.ok());
  EXPECT_LT(excl->groups[0].region.bounds.x_max, 0.5);
  EXPECT_DOUBLE_EQ(halves->groups[0].region.bounds.x_max, 0.5);
}

TEST(Compiler, FollowsTheConfiguredShelfCount) {
  auto four = workspace_from_config(nlohmann::json{{"shelves", 4}});
  ASSERT_TRUE(four.ok());
  auto ok = compile_instruction("Put the cups on the fourth shelf and the bowls on the bottom two shelves", *four);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_DOUBLE_EQ(ok->groups[0].region.bounds.y_min, 0.75);
  EXPECT_EQ(ok->groups[1].region.boxes.size(), 2u);
  auto middle = compile_instruction("Put the cups on the middle shelf", *four);
  ASSERT_FALSE(middle.ok());
  EXPECT_NE(middle.error().message.find("ambiguous"), std::string::npos);
}

TEST(Compiler, AcceptsConfiguredExtraCategories) {
  CompilerOptions opts;
  opts.extra_categories = {"widget"};
  auto goal = compile_instruction("Put the red widgets on the top shelf", default_workspace(), opts);
  ASSERT_TRUE(goal.ok()) << goal.error().message;
  EXPECT_EQ(goal->groups[0].query, "red widgets");
  EXPECT_EQ(goal->groups[0].attributes.categories, std::vector<std::string>{"widget"});
}

TEST(Compiler, IsDeterministic) {
  const char* text =
      "Sort the blocks by colour: red on the top shelf, green on the middle shelf and blue on the bottom shelf";
  auto a = compile_instruction(text, default_workspace());
  auto b = compile_instruction(text, default_workspace());
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(*a, *b);
}

TEST(Compiler, RefusesOverlongInstruction) {
  const std::string text(kMaxInstructionChars + 1, 'a');
  auto goal = compile_instruction(text, default_workspace());
  ASSERT_FALSE(goal.ok());
  EXPECT_NE(goal.error().message.find("at most 4096 characters"), std::string::npos);
}

TEST(Compiler, VocabularyListsEveryKind) {
  const Vocabulary& v = vocabulary();
  EXPECT_NE(std::find(v.colours.begin(), v.colours.end(), "blue"), v.colours.end());
  EXPECT_NE(std::find(v.materials.begin(), v.materials.end(), "metal"), v.materials.end());
  EXPECT_NE(std::find(v.shapes.begin(), v.shapes.end(), "round"), v.shapes.end());
  EXPECT_NE(std::find(v.sizes.begin(), v.sizes.end(), "small"), v.sizes.end());
  EXPECT_NE(std::find(v.categories.begin(), v.categories.end(), "cup"), v.categories.end());
}

}  // namespace
}  // namespace grasp::planner
