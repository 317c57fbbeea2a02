#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "grasp/planner/planner.hpp"
#include "grasp/planner/workspace.hpp"

namespace grasp::planner {
namespace {

using nlohmann::json;

TEST(Workspace, LeftAndRightExcludeTheCentreByDefault) {
  const WorkspaceLayout w = default_workspace();
  const Span l = column_span(w, Column::kLeft);
  const Span c = column_span(w, Column::kCentre);
  const Span r = column_span(w, Column::kRight);
  EXPECT_DOUBLE_EQ(l.lo, w.x_min);
  EXPECT_DOUBLE_EQ(l.hi, c.lo);
  EXPECT_DOUBLE_EQ(c.hi, r.lo);
  EXPECT_DOUBLE_EQ(r.hi, w.x_max);
  EXPECT_NEAR(c.hi - c.lo, w.centre_fraction * (w.x_max - w.x_min), 1e-12);
  EXPECT_LT(l.hi, 0.5);
}

TEST(Workspace, ExactHalvesMeetInTheMiddle) {
  WorkspaceLayout w = default_workspace();
  w.exact_halves = true;
  EXPECT_DOUBLE_EQ(column_span(w, Column::kLeft).hi, 0.5);
  EXPECT_DOUBLE_EQ(column_span(w, Column::kRight).lo, 0.5);
}

TEST(Workspace, ColumnsFollowTheUnitExtent) {
  WorkspaceLayout w = default_workspace();
  w.x_min = 0.2;
  w.x_max = 0.8;
  EXPECT_DOUBLE_EQ(column_span(w, Column::kLeftHalf).lo, 0.2);
  EXPECT_DOUBLE_EQ(column_span(w, Column::kLeftHalf).hi, 0.5);
  EXPECT_DOUBLE_EQ(column_span(w, Column::kAll).hi, 0.8);
}

TEST(Workspace, RegionHasOneInsetBoxPerShelfAndUninsetBounds) {
  const WorkspaceLayout w = default_workspace();
  const Place p{0b110, Column::kAll, VerticalHalf::kNone, false};
  const Region r = make_region(w, std::span<const Place>(&p, 1));
  ASSERT_EQ(r.boxes.size(), 2u);
  EXPECT_NEAR(r.boxes[0].y_min(), w.shelves[1].y_min + w.margin, 1e-12);
  EXPECT_NEAR(r.boxes[1].y_max(), w.shelves[2].y_max - w.margin, 1e-12);
  EXPECT_NEAR(r.boxes[0].x_min(), w.x_min + w.margin, 1e-12);
  EXPECT_DOUBLE_EQ(r.bounds.y_min, w.shelves[1].y_min);
  EXPECT_DOUBLE_EQ(r.bounds.y_max, w.shelves[2].y_max);
  EXPECT_EQ(r.name, "bottom two shelves");
}

TEST(Workspace, DescribesShelfSets) {
  const WorkspaceLayout w = default_workspace();
  EXPECT_EQ(describe_shelves(w, 0b001), "top shelf");
  EXPECT_EQ(describe_shelves(w, 0b011), "top two shelves");
  EXPECT_EQ(describe_shelves(w, 0b101), "top and bottom shelves");
  EXPECT_EQ(describe_shelves(w, 0b111), "all shelves");
  EXPECT_EQ(describe_place(w, Place{0b100, Column::kRight, VerticalHalf::kNone, true}), "bottom right corner");
  EXPECT_EQ(describe_place(w, Place{0b111, Column::kLeft, VerticalHalf::kNone, false}), "left side");
  EXPECT_EQ(describe_place(w, Place{0, Column::kAll, VerticalHalf::kTop, false}), "top half");
}

TEST(WorkspaceConfig, BuildsEqualBandsFromACount) {
  auto w = workspace_from_config(json{{"shelves", 4}, {"y_min", 0.1}, {"y_max", 0.9}, {"exact_halves", true}});
  ASSERT_TRUE(w.ok()) << w.error().message;
  ASSERT_EQ(w->shelves.size(), 4u);
  EXPECT_EQ(w->shelves[0].name, "top");
  EXPECT_EQ(w->shelves[3].name, "bottom");
  EXPECT_DOUBLE_EQ(w->shelves[0].y_min, 0.1);
  EXPECT_NEAR(w->shelves[1].y_min, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(w->shelves[3].y_max, 0.9);
  EXPECT_TRUE(w->exact_halves);
}

TEST(WorkspaceConfig, AcceptsExplicitBands) {
  auto w =
      workspace_from_config(json{{"shelves", json::array({json{{"name", "upper"}, {"y_min", 0.05}, {"y_max", 0.5}},
                                                          json{{"name", "lower"}, {"y_min", 0.5}, {"y_max", 0.95}}})}});
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_EQ(w->shelves[1].name, "lower");
}

TEST(WorkspaceConfig, NamesTheBadKeyAndRange) {
  auto zero = workspace_from_config(json{{"shelves", 0}});
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.error().message, "workspace.shelves: must be in [1, 16], got 0");
  auto margin = workspace_from_config(json{{"margin", 0.5}});
  ASSERT_FALSE(margin.ok());
  EXPECT_EQ(margin.error().message, "workspace.margin: must be in [0, 0.2], got 0.5");
  auto unknown = workspace_from_config(json{{"shelfs", 3}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message,
            "workspace.shelfs: unknown key (allowed: shelves, y_min, y_max, x_min, x_max, centre_fraction, "
            "exact_halves, margin)");
  auto overlap =
      workspace_from_config(json{{"shelves", json::array({json{{"name", "a"}, {"y_min", 0.0}, {"y_max", 0.6}},
                                                          json{{"name", "b"}, {"y_min", 0.4}, {"y_max", 1.0}}})}});
  ASSERT_FALSE(overlap.ok());
  EXPECT_NE(overlap.error().message.find("workspace.shelves[1]"), std::string::npos);
  auto bands_and_y = workspace_from_config(
      json{{"shelves", json::array({json{{"name", "a"}, {"y_min", 0.0}, {"y_max", 1.0}}})}, {"y_min", 0.1}});
  ASSERT_FALSE(bands_and_y.ok());
  EXPECT_EQ(bands_and_y.error().message,
            "workspace.y_min: only allowed with a shelf count (shelf bands carry their own)");
  auto inverted = workspace_from_config(json{{"shelves", 2}, {"y_min", 0.6}, {"y_max", 0.4}});
  ASSERT_FALSE(inverted.ok());
  EXPECT_EQ(inverted.error().message, "workspace.y_max: must be > workspace.y_min (0.6), got 0.4");
}

TEST(PlannerConfig, NamesTheFullPathOfNestedSections) {
  const auto nested = planner_config_from_json(json{{"planner", {{"workspace", {{"margin", 0.5}}}}}});
  ASSERT_FALSE(nested.ok());
  EXPECT_EQ(nested.error().message, "planner.workspace.margin: must be in [0, 0.2], got 0.5");
  const auto top = planner_config_from_json(json{{"compiler", {{"extra_categories", {"mug", ""}}}}});
  ASSERT_FALSE(top.ok());
  EXPECT_EQ(top.error().message, "compiler.extra_categories[1]: must not be empty");
  const auto unknown = planner_config_from_json(json{{"planner", {{"lm", 1}}}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message, "planner.lm: unknown key (allowed: workspace, llm, compiler)");
}

}  // namespace
}  // namespace grasp::planner
