// Replays the committed LLM-reply seed corpus (tests/fuzz/corpus/llm_reply/) through the fuzz
// harness's checks in the normal build, so ./grasp test runs them with any compiler.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <gtest/gtest.h>

#include "llm_reply_harness.hpp"

namespace grasp::planner {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> corpus() {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(GRASP_FUZZ_CORPUS_DIR) / "llm_reply";
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.is_regular_file()) files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(LlmReplyCorpus, EverySeedHoldsTheHarnessInvariants) {
  const auto files = corpus();
  ASSERT_GE(files.size(), 10u) << "seed corpus missing in " << GRASP_FUZZ_CORPUS_DIR;
  for (const auto& f : files) {
    const auto data = read_file(f);
    EXPECT_EQ(fuzz::check_llm_reply(data.data(), data.size()), "") << f.filename();
  }
}

TEST(LlmReplyCorpus, TheValidSeedBecomesAGoal) {
  const auto data = read_file(fs::path(GRASP_FUZZ_CORPUS_DIR) / "llm_reply" / "valid_goal.json");
  ASSERT_FALSE(data.empty());
  const std::string text(data.begin(), data.end());
  auto g = goal_from_reply(text, fuzz::kFuzzInstruction, default_workspace());
  ASSERT_TRUE(g.ok()) << g.error().describe();
  EXPECT_EQ(g->groups.at(0).query, "blue objects");
}

TEST(LlmReplyCorpus, AQueryOverTheWireLimitIsRefusedByName) {
  const auto data = read_file(fs::path(GRASP_FUZZ_CORPUS_DIR) / "llm_reply" / "long_query.json");
  const std::string text(data.begin(), data.end());
  auto g = goal_from_reply(text, fuzz::kFuzzInstruction, default_workspace());
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("group 0 query: 207 bytes, the wire allows 128"), std::string::npos)
      << g.error().message;
}

}  // namespace
}  // namespace grasp::planner
