#include "grasp/experiments/ground_truth.hpp"

#include <algorithm>
#include <set>
#include <string>

#include <gtest/gtest.h>

namespace grasp::experiments {
namespace {

std::set<std::string> matching(std::string_view query) {
  std::set<std::string> out;
  for (const auto& o : sim::catalogue()) {
    if (object_matches(o, query)) out.insert(o.name);
  }
  return out;
}

TEST(GroundTruth, MetalThingsAreTheObjectsWithMetalInThem) {
  const auto m = matching("metal things");
  for (const char* name : {"metal can", "wrench", "spoon"}) EXPECT_TRUE(m.count(name)) << name;
  EXPECT_FALSE(m.count("blue cup"));
  for (const auto& name : m) {
    EXPECT_TRUE(sim::catalogue()[*sim::find_object(name)].has_material("metal")) << name;
  }
}

TEST(GroundTruth, BlueObjectsAreExactlyTheBlueOnes) {
  EXPECT_EQ(matching("all the blue objects"), (std::set<std::string>{"blue cup", "blue block", "blue ball"}));
}

TEST(GroundTruth, PaperNamesWithPunctuationMatchTheirObject) {
  EXPECT_TRUE(matching("letter 'T'").count("letter T"));
  EXPECT_FALSE(matching("letter 'T'").count("letter L"));
  EXPECT_TRUE(matching("black & yellow screwdriver").count("black and yellow screwdriver"));
  EXPECT_TRUE(matching("bubble wrap").count("bubble wrap"));
}

TEST(GroundTruth, ExcludedPhrasesRemoveObjectsFromAGroup) {
  const auto& cup = sim::catalogue()[*sim::find_object("blue cup")];
  EXPECT_TRUE(object_matches_group(cup, "blue objects", {}));
  EXPECT_FALSE(object_matches_group(cup, "blue objects", {"cups"}));
}

TEST(GroundTruth, QueryWordsDropFillerAndSingularize) {
  EXPECT_EQ(query_words("all the Red blocks"), (std::vector<std::string>{"red", "block"}));
}

}  // namespace
}  // namespace grasp::experiments
