// Which backend answers which query (the hybrid table in scene_detector.hpp): the embedded
// detector for colour and grey/metal queries, the oracle only for queries with no colour or
// material word.
#include "grasp/experiments/scene_detector.hpp"

#include <gtest/gtest.h>

namespace grasp::experiments {
namespace {

std::unique_ptr<SceneDetector> make(DetectorMode mode) {
  SceneDetectorConfig cfg;
  cfg.mode = mode;
  cfg.noise = false;
  return SceneDetector::create(cfg, 1).value();
}

TEST(SceneDetector, HybridSendsOnlyQueriesWithoutColourOrMaterialToTheOracle) {
  const auto d = make(DetectorMode::kHybrid);
  for (const char* q : {"metal things", "silver spoon", "blue objects", "pink bottle", "black and yellow screwdriver",
                        "lime green scissors", "brown rectangular prism"})
    EXPECT_FALSE(d->uses_oracle(q)) << q;
  for (const char* q : {"bubble wrap", "letter T"}) EXPECT_TRUE(d->uses_oracle(q)) << q;
}

TEST(SceneDetector, EmbeddedAndOracleModesAnswerEveryQueryThemselves) {
  const auto e = make(DetectorMode::kEmbedded);
  const auto o = make(DetectorMode::kOracle);
  for (const char* q : {"metal things", "blue objects", "bubble wrap", "letter T"}) {
    EXPECT_FALSE(e->uses_oracle(q)) << q;
    EXPECT_TRUE(o->uses_oracle(q)) << q;
  }
}

}  // namespace
}  // namespace grasp::experiments
