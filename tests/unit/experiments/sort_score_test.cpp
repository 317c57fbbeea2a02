#include "grasp/experiments/sort_score.hpp"

#include <gtest/gtest.h>

namespace grasp::experiments {
namespace {

GoalState blue_on_top() {
  GoalState g;
  g.instruction = "put the blue objects on the top shelf";
  g.workspace = default_workspace();
  Group grp;
  grp.query = "blue objects";
  grp.region.name = "top shelf";
  grp.region.boxes = {Box{0.5, 0.3, 0.4, 0.2}};
  grp.region.bounds = Bounds{0.3, 0.7, 0.2, 0.4};
  g.groups.push_back(grp);
  return g;
}

TEST(SortScore, SuccessNeedsEveryObjectOfInterestInsideItsRegionAndNothingElseMoved) {
  const GoalState g = blue_on_top();
  std::vector<ObjectFinal> objs = {{"blue cup", sim::Support::kShelf, Box{0.5, 0.3, 0.05, 0.05}},
                                   {"blue ball", sim::Support::kShelf, Box{0.4, 0.35, 0.05, 0.05}},
                                   {"pink bottle", sim::Support::kTable, std::nullopt}};
  auto s = score_sort(g, objs);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(s->success);
  EXPECT_EQ(s->objects_of_interest, 2u);
  EXPECT_EQ(s->placed_correctly, 2u);

  objs[1].shelf_box = Box{0.4, 0.6, 0.05, 0.05};  // on the shelf below: outside phi
  s = score_sort(g, objs);
  EXPECT_FALSE(s->success);
  EXPECT_EQ(s->placed_correctly, 1u);
  EXPECT_EQ(s->misplaced, 1u);

  objs[1].shelf_box = Box{0.4, 0.35, 0.05, 0.05};
  objs[2].support = sim::Support::kShelf;  // a distractor moved onto a shelf
  objs[2].shelf_box = Box{0.5, 0.3, 0.05, 0.05};
  s = score_sort(g, objs);
  EXPECT_FALSE(s->success);
  EXPECT_EQ(s->misplaced, 1u);
}

TEST(SortScore, SimResultObjectsAreParsedAndBadOnesNamed) {
  auto j = nlohmann::json::parse(R"({"objects": [{"name": "blue cup", "support": "shelf", "shelf": 0,
                                      "shelf_image_box": [0.5, 0.3, 0.1, 0.1]},
                                     {"name": "spoon", "support": "table", "shelf": -1}]})");
  auto objs = objects_from_sim_result(j);
  ASSERT_TRUE(objs.ok());
  ASSERT_EQ(objs->size(), 2u);
  EXPECT_EQ((*objs)[0].support, sim::Support::kShelf);
  ASSERT_TRUE((*objs)[0].shelf_box);
  EXPECT_FALSE((*objs)[1].shelf_box);
  j["objects"][1]["support"] = "ceiling";
  auto bad = objects_from_sim_result(j);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("objects[1].support"), std::string::npos);
  const std::vector<ObjectFinal> unknown = {{"flying saucer", sim::Support::kTable, std::nullopt}};
  EXPECT_FALSE(score_sort(blue_on_top(), unknown).ok());
}

}  // namespace
}  // namespace grasp::experiments
