// The embedded detector on the simulator's own renders (firmware/sim): each easy-level target
// whose primary colour the detector grounds must be found, with its box centre inside the
// renderer's ground-truth box. Built only when grasp_sim is part of the build.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "grasp/perception/embedded_detector.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::perception {
namespace {

struct Case {
  const char* target;  // catalogue object, alone on the table (easy level)
  const char* query;
};

class SimFrames : public ::testing::TestWithParam<Case> {};

TEST_P(SimFrames, EasyTargetIsFoundInsideItsGroundTruthBox) {
  const Case c = GetParam();
  sim::ScenarioSpec spec;
  spec.level = sim::Level::kEasy;
  spec.target = c.target;
  spec.seed = 3;
  auto sc = sim::generate_scenario(spec);
  ASSERT_TRUE(sc.ok()) << sc.error().message;
  sim::WorldConfig cfg;
  cfg.table_colour = {150, 150, 148};  // the experiments' neutral table
  cfg.table_texture = sim::Texture::kPlain;
  auto world = sim::World::create(cfg, *sc);
  ASSERT_TRUE(world.ok()) << world.error().message;
  sim::Renderer renderer;
  image::RgbImage frame;
  std::vector<sim::GroundTruthBox> gt;
  world->render(CameraId::kEffector, renderer, frame, &gt);
  const auto target = world->find(c.target);
  ASSERT_TRUE(target.has_value());
  const sim::GroundTruthBox* truth = nullptr;
  for (const auto& g : gt)
    if (g.id == *target) truth = &g;
  ASSERT_NE(truth, nullptr) << c.target << " is not in the effector camera's view";

  EmbeddedDetectorConfig dcfg;
  dcfg.on_warning = [](std::string_view) {};
  auto det = EmbeddedDetector::create(dcfg).value();
  const std::vector<std::string> q = {c.query};
  auto dets = det->detect(frame, q);
  ASSERT_TRUE(dets.ok());
  if (dets->empty()) {
    // Diagnose: what does the colour alone find?
    const std::vector<std::string> colour_only = {std::string(c.query).substr(0, std::string(c.query).find(' '))};
    std::string seen;
    // Held in a local: a range-for over *temporary would iterate a destroyed Result.
    const auto colour_dets = det->detect(frame, colour_only);
    if (colour_dets) {
      for (const auto& d : *colour_dets) {
        seen += " [" + std::to_string(d.box.cx) + "," + std::to_string(d.box.cy) + "," + std::to_string(d.box.w) + "," +
                std::to_string(d.box.h) + "]";
      }
    }
    FAIL() << c.query << ": nothing found; colour alone finds" << seen << "; truth [" << truth->visible_box.cx << ","
           << truth->visible_box.cy << "," << truth->visible_box.w << "," << truth->visible_box.h << "]";
  }
  // The box the highest-logit selector takes (detections come in scan order).
  const Box& best = std::max_element(dets->begin(), dets->end(), [](const Detection& a, const Detection& b) {
                      return a.logit < b.logit;
                    })->box;
  const Box& t = truth->visible_box;
  EXPECT_GE(best.cx, t.x_min());
  EXPECT_LE(best.cx, t.x_max());
  EXPECT_GE(best.cy, t.y_min());
  EXPECT_LE(best.cy, t.y_max());
}

INSTANTIATE_TEST_SUITE_P(Catalogue, SimFrames,
                         ::testing::Values(Case{"pink bottle", "pink bottle"}, Case{"yellow tape", "yellow tape"},
                                           Case{"blue ball", "blue objects"}, Case{"blue block", "blue block"},
                                           Case{"green apple", "green apple"}, Case{"red bottle", "red bottle"}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           std::string n = i.param.target;
                           for (auto& ch : n)
                             if (ch == ' ') ch = '_';
                           return n;
                         });

}  // namespace
}  // namespace grasp::perception
