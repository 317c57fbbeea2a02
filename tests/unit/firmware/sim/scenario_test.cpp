#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <set>
#include <string>

#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {
namespace {

Scenario make(Level level, std::string_view target, std::uint64_t seed) {
  ScenarioSpec spec;
  spec.level = level;
  spec.target = std::string(target);
  spec.seed = seed;
  auto sc = generate_scenario(spec);
  EXPECT_TRUE(sc.ok()) << (sc.ok() ? "" : sc.error().describe());
  return sc.ok() ? *sc : Scenario{};
}

// Visible fraction of the target from the arm's start camera, turned to look at it.
double target_visible_fraction(const Scenario& sc) {
  WorldConfig cfg;
  cfg.effector = {96, 72, 62.2};
  auto w = World::create(cfg, sc);
  EXPECT_TRUE(w.ok());
  CameraModel cam = w->camera(CameraId::kEffector);
  const ObjectState& t = w->objects()[0];
  cam.pose = CameraModel::look_at(cam.pose.t, t.pose.apply(t.spec->centre_m()));
  std::vector<DrawItem> items;
  w->draw_list(CameraId::kEffector, items);
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  r.render(items, cam, w->lighting(), 1, img, &gt);
  for (const auto& g : gt)
    if (g.id == 0) return g.visible_fraction();
  return 0.0;
}

TEST(Catalogue, HasThePapersNineObjectsWithMetadata) {
  ASSERT_EQ(paper_objects().size(), 9u);
  for (std::string_view name : paper_objects()) {
    auto idx = find_object(name);
    ASSERT_TRUE(idx.ok()) << name;
    const ObjectSpec& o = catalogue()[*idx];
    EXPECT_TRUE(o.paper_object);
    EXPECT_FALSE(o.colours.empty());
    EXPECT_FALSE(o.materials.empty());
    EXPECT_FALSE(o.parts.empty());
    EXPECT_FALSE(similar_objects(name).empty()) << name;
  }
  EXPECT_TRUE(catalogue()[*find_object("black & yellow screwdriver")].has_colour("yellow"));
  EXPECT_TRUE(catalogue()[*find_object("lime green scissors")].has_colour("lime green"));
}

TEST(Catalogue, NamesAreUniqueAndUnknownNamesAreReported) {
  std::set<std::string> names;
  for (const ObjectSpec& o : catalogue()) EXPECT_TRUE(names.insert(o.name).second) << o.name;
  auto r = find_object("purple elephant");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_NE(r.error().message.find("purple elephant"), std::string::npos);
}

TEST(Scenario, ObjectCountsGrowWithLevel) {
  for (std::string_view t : paper_objects()) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const Scenario e = make(Level::kEasy, t, seed);
      const Scenario m = make(Level::kMedium, t, seed);
      const Scenario h = make(Level::kHard, t, seed);
      EXPECT_EQ(e.objects.size(), 1u);
      EXPECT_GE(m.objects.size(), 3u);
      EXPECT_LE(m.objects.size(), 4u);
      EXPECT_GE(h.objects.size(), 5u);
      EXPECT_EQ(m.objects[0].name, std::string(t));
      EXPECT_EQ(h.objects[0].name, std::string(t));
      // Medium and hard include at least one look-alike of the target.
      const auto similar = similar_objects(t);
      for (const Scenario* s : {&m, &h}) {
        bool has_similar = false;
        for (const auto& o : s->objects)
          for (auto n : similar) has_similar = has_similar || o.name == n;
        EXPECT_TRUE(has_similar) << t << " seed " << seed;
      }
    }
  }
}

TEST(Scenario, PlacementsStayOnTheTableWithoutOverlap) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Scenario h = make(Level::kHard, "magenta marker", seed);
    for (std::size_t i = 0; i < h.objects.size(); ++i) {
      EXPECT_GE(h.objects[i].x_m, 0.0);
      EXPECT_LE(h.objects[i].x_m, 0.60);
      EXPECT_GE(h.objects[i].y_m, 0.0);
      EXPECT_LE(h.objects[i].y_m, 0.40);
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_GT(std::hypot(h.objects[i].x_m - h.objects[j].x_m, h.objects[i].y_m - h.objects[j].y_m), 0.01);
    }
  }
}

TEST(Scenario, OcclusionIncreasesWithLevel) {
  double sum[3] = {0, 0, 0};
  int n = 0;
  for (std::string_view t : paper_objects()) {
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      sum[0] += target_visible_fraction(make(Level::kEasy, t, seed));
      sum[1] += target_visible_fraction(make(Level::kMedium, t, seed));
      sum[2] += target_visible_fraction(make(Level::kHard, t, seed));
      ++n;
    }
  }
  const double easy = sum[0] / n, medium = sum[1] / n, hard = sum[2] / n;
  EXPECT_GT(easy, 0.98);
  EXPECT_LT(medium, easy - 0.03);
  EXPECT_LT(hard, medium - 0.1);
}

TEST(Scenario, SameSpecGivesTheSameSceneAndSeedsDiffer) {
  const Scenario a = make(Level::kHard, "pink bottle", 11);
  const Scenario b = make(Level::kHard, "pink bottle", 11);
  const Scenario c = make(Level::kHard, "pink bottle", 12);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].name, b.objects[i].name);
    EXPECT_EQ(a.objects[i].x_m, b.objects[i].x_m);
    EXPECT_EQ(a.objects[i].yaw_deg, b.objects[i].yaw_deg);
  }
  EXPECT_NE(a.objects[0].x_m, c.objects[0].x_m);
}

TEST(Scenario, SortingSceneHasBlueObjectsAndMetalThings) {
  auto sc = sorting_scenario(3);
  ASSERT_TRUE(sc.ok());
  int blue = 0, metal = 0;
  for (const auto& o : sc->objects) {
    const ObjectSpec& s = catalogue()[*find_object(o.name)];
    blue += s.has_colour("blue");
    metal += s.materials.front() == "metal";
  }
  EXPECT_EQ(blue, 3);
  EXPECT_GE(metal, 3);
  EXPECT_TRUE(sc->target.empty());
}

// The layout of a seed is the same on every machine. Recorded on x86-64; aarch64 used to lay
// out another table for the same seed, because add_anywhere drew x and y as two arguments of
// one call, whose evaluation order is unspecified (GCC: right to left on x86-64, left to right
// on aarch64). This runs under qemu in the aarch64 build.
TEST(Scenario, SortingSceneLayoutOfASeedIsTheSameOnEveryMachine) {
  struct Expected {
    const char* name;
    double x_m, y_m;
  };
  const Expected expected[] = {
      {"blue cup", 0.094063421266368019, 0.26738613874600842},
      {"blue block", 0.37142494521958808, 0.2662935484442267},
      {"blue ball", 0.20337572066402976, 0.18340892915185822},
      {"metal can", 0.13406303537506487, 0.12197272613877291},
      {"wrench", 0.44262203739483719, 0.13170638454020545},
      {"spoon", 0.53295510316627925, 0.28101201977308543},
      {"pink bottle", 0.19874117267437649, 0.29898026298741021},
      {"yellow tape", 0.31843394662587943, 0.10380526350038677},
  };
  auto sc = sorting_scenario(1);
  ASSERT_TRUE(sc.ok());
  ASSERT_EQ(sc->objects.size(), std::size(expected));
  for (std::size_t i = 0; i < std::size(expected); ++i) {
    EXPECT_EQ(sc->objects[i].name, expected[i].name);
    // 1e-12 m: far below any layout difference, above an ulp of rounding.
    EXPECT_NEAR(sc->objects[i].x_m, expected[i].x_m, 1e-12) << expected[i].name;
    EXPECT_NEAR(sc->objects[i].y_m, expected[i].y_m, 1e-12) << expected[i].name;
  }
}

TEST(Scenario, UnknownTargetIsAnError) {
  ScenarioSpec spec;
  spec.target = "flux capacitor";
  auto sc = generate_scenario(spec);
  ASSERT_FALSE(sc.ok());
  EXPECT_NE(sc.error().message.find("flux capacitor"), std::string::npos);
}

TEST(Scenario, LevelNamesRoundTrip) {
  for (Level l : {Level::kEasy, Level::kMedium, Level::kHard}) {
    Level back = Level::kEasy;
    ASSERT_TRUE(parse_level(to_string(l), back));
    EXPECT_EQ(back, l);
  }
  Level x;
  EXPECT_FALSE(parse_level("nightmare", x));
}

}  // namespace
}  // namespace grasp::sim
