// The rule compiler's accuracy on a written test set (instructions.jsonl): instructions over
// the paper's four user-study categories -- two-group cross constraints, triple-attribute
// filtering, three-way spatial partition, overlapping constraints -- with the goal state each
// should give. An instruction counts when its whole goal state matches: the groups in order,
// each one's detector query, exclusions and region (boxes and bounds), and the attributes where
// the line gives them. The accuracy is printed; below 95 % the test fails.
//
//   build/host/tests/planner_testset_test --gtest_filter='*Accuracy*'
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "expected_places.hpp"
#include "grasp/planner/rule_compiler.hpp"
#include "grasp/planner/validate.hpp"
#include "grasp/planner/workspace.hpp"

namespace grasp::planner::cases {
std::string_view instruction_set_text();
namespace {

std::vector<nlohmann::json> instruction_set() {
  std::vector<nlohmann::json> out;
  std::istringstream in{std::string(instruction_set_text())};
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

// Why the compiled goal differs from the line's expectation; empty when it matches.
std::string mismatch(const nlohmann::json& c, const WorkspaceLayout& w) {
  const std::string instruction = c.at("instruction");
  auto goal = compile_instruction(instruction, w);
  if (!goal.ok()) return "refused: " + goal.error().message;
  const auto& want = c.at("groups");
  std::string got;
  for (const auto& g : goal->groups) got += " \"" + g.query + "\" in " + g.region.name + ";";
  if (goal->groups.size() != want.size()) return std::to_string(goal->groups.size()) + " groups:" + got;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const Group& g = goal->groups[i];
    const auto& e = want[i];
    if (g.query != e.at("query").get<std::string>()) return "query \"" + g.query + "\";" + got;
    const Region r = make_region(w, places_of(e.at("where")));
    if (g.region.boxes != r.boxes || g.region.bounds != r.bounds) return "\"" + g.query + "\" in " + g.region.name;
    const auto exclude = e.value("exclude", std::vector<std::string>{});
    if (g.exclude != exclude) return "\"" + g.query + "\" excludes " + nlohmann::json(g.exclude).dump();
    for (const char* key : {"colours", "materials", "categories"}) {
      if (!e.contains(key)) continue;
      const auto& list = std::string(key) == "colours"     ? g.attributes.colours
                         : std::string(key) == "materials" ? g.attributes.materials
                                                           : g.attributes.categories;
      if (list != e.at(key).get<std::vector<std::string>>()) return "\"" + g.query + "\" " + key;
    }
  }
  if (goal->instruction != instruction || goal->workspace != w) return "instruction or workspace not kept";
  if (auto v = validate_goal(*goal, w); !v.ok()) return "invalid goal: " + v.error().message;
  return {};
}

TEST(RuleCompilerTestSet, CoversTheFourUserStudyCategoriesAndTheTableIObjects) {
  const auto set = instruction_set();
  EXPECT_GE(set.size(), 150u);
  std::map<std::string, int> per_category;
  std::string all;
  for (const auto& c : set) {
    ++per_category[c.at("category").get<std::string>()];
    all += c.at("instruction").get<std::string>() + "\n";
  }
  for (const char* cat : {"cross", "triple", "three-way", "overlap"}) EXPECT_GE(per_category[cat], 30) << cat;
  EXPECT_EQ(per_category.size(), 4u);
  // Table I of the paper, by its own names.
  for (const char* name : {"Brown Block", "Bubble Wrap", "Pink Bottle", "Brown Rect Prism", "Yellow Tape", "Letter 'T'",
                           "Black & Yellow Screwdriver", "Magenta Marker", "Lime Green Scissors"}) {
    const std::string lower = [&] {
      std::string s = name;
      for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      return s;
    }();
    EXPECT_TRUE(all.find(name) != std::string::npos || all.find(lower) != std::string::npos) << name;
  }
}

TEST(RuleCompilerTestSet, AccuracyIsAtLeast95Percent) {
  const auto set = instruction_set();
  const WorkspaceLayout w = default_workspace();
  std::map<std::string, std::pair<int, int>> per_category;  // exact, total
  int exact = 0;
  for (const auto& c : set) {
    const std::string why = mismatch(c, w);
    auto& [ok, total] = per_category[c.at("category").get<std::string>()];
    ++total;
    if (why.empty()) {
      ++ok;
      ++exact;
    } else {
      std::printf("  MISS [%s] %s\n       %s\n", c.at("category").get<std::string>().c_str(),
                  c.at("instruction").get<std::string>().c_str(), why.c_str());
    }
  }
  for (const auto& [cat, n] : per_category) {
    std::printf("rule compiler test set: %-10s %3d/%3d exact\n", cat.c_str(), n.first, n.second);
  }
  const double accuracy = set.empty() ? 0.0 : 100.0 * exact / static_cast<double>(set.size());
  std::printf("rule compiler test set: %d/%zu exact goal states (%.1f %%)\n", exact, set.size(), accuracy);
  EXPECT_GE(accuracy, 95.0);
}

}  // namespace
}  // namespace grasp::planner::cases
