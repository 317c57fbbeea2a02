// proto/PROTOCOL.md promises that every rule has a test: each **F01**-style rule id in it
// must have a gtest suite named Rule<id> in this binary.
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace {

TEST(RuleIndex, EveryRuleInProtocolMdHasATestSuite) {
  std::ifstream f(GRASP_PROTOCOL_MD);
  ASSERT_TRUE(f) << "cannot open " << GRASP_PROTOCOL_MD;
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  std::set<std::string> rules;
  const std::regex id(R"(\*\*([FDM][0-9]{2})\*\*)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), id); it != std::sregex_iterator(); ++it) {
    rules.insert((*it)[1]);
  }
  EXPECT_GE(rules.size(), 30u);
  std::set<std::string> suites;
  const auto* unit = ::testing::UnitTest::GetInstance();
  for (int i = 0; i < unit->total_test_suite_count(); ++i) suites.insert(unit->GetTestSuite(i)->name());
  for (const auto& r : rules) EXPECT_TRUE(suites.count("Rule" + r)) << "rule " << r << " has no test suite Rule" << r;
  for (const auto& s : suites) {
    if (s.rfind("Rule", 0) == 0 && s != "RuleIndex") {
      EXPECT_TRUE(rules.count(s.substr(4))) << s << " tests no rule in PROTOCOL.md";
    }
  }
}

}  // namespace
