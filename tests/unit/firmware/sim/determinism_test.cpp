#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "grasp/sim/rng.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {
namespace {

struct Trace {
  std::vector<std::uint64_t> states;
  std::uint64_t effector_frame = 0;
  std::uint64_t shelf_frame = 0;
};

// A scripted 2 s run: sinusoidal pulses on every channel at 50 Hz, a frame at the end.
Trace run(std::uint64_t seed) {
  ScenarioSpec spec;
  spec.level = Level::kMedium;
  spec.target = "pink bottle";
  spec.seed = seed;
  auto sc = generate_scenario(spec);
  EXPECT_TRUE(sc.ok());
  WorldConfig cfg;
  cfg.effector = {80, 60, 62.2};
  cfg.shelf_camera = {80, 60, 58.0};
  auto w = World::create(cfg, *sc);
  EXPECT_TRUE(w.ok());
  Trace t;
  std::vector<std::uint16_t> pulses(w->arm().channel_count());
  for (int tick = 0; tick < 100; ++tick) {
    for (std::size_t c = 0; c < pulses.size(); ++c)
      pulses[c] = static_cast<std::uint16_t>(1500 + 300 * std::sin(0.05 * tick + static_cast<double>(c)));
    w->arm().command_pulses_us(pulses);
    w->step(20'000);
    t.states.push_back(w->state_hash());
  }
  Renderer r;
  image::RgbImage img;
  w->render(CameraId::kEffector, r, img);
  t.effector_frame = image_hash(img);
  w->render(CameraId::kShelf, r, img);
  t.shelf_frame = image_hash(img);
  return t;
}

TEST(Determinism, SameSeedGivesBitIdenticalTrajectoryAndFrames) {
  const Trace a = run(5), b = run(5);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.effector_frame, b.effector_frame);
  EXPECT_EQ(a.shelf_frame, b.shelf_frame);
}

TEST(Determinism, DifferentSeedGivesDifferentSceneAndFrames) {
  const Trace a = run(5), b = run(6);
  EXPECT_NE(a.states.back(), b.states.back());
  EXPECT_NE(a.effector_frame, b.effector_frame);
  EXPECT_NE(a.shelf_frame, b.shelf_frame);
}

TEST(Determinism, StepSizeDoesNotChangeWhereTheArmEndsUp) {
  // Lockstep: the caller's dt is split into fixed substeps, so 1 x 20 ms == 20 x 1 ms
  // whenever 1 ms is a multiple of the substep.
  auto sc = generate_scenario(ScenarioSpec{Level::kEasy, "brown block", {}, 1});
  ASSERT_TRUE(sc.ok());
  WorldConfig cfg;
  cfg.max_substep_us = 1000;
  auto a = World::create(cfg, *sc);
  auto b = World::create(cfg, *sc);
  JointState q = sc->arm_start;
  q.yaw_deg = 30.0;
  q.gantry_x_m = 0.4;
  a->arm().command_joints(q);
  b->arm().command_joints(q);
  for (int i = 0; i < 10; ++i) a->step(20'000);
  for (int i = 0; i < 200; ++i) b->step(1'000);
  EXPECT_EQ(a->now_us(), b->now_us());
  EXPECT_EQ(a->state_hash(), b->state_hash());
}

TEST(Determinism, RngStreamsAreReproducibleAndForksIndependent) {
  Rng a(9), b(9);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next_u64(), b.next_u64());
  Rng base(9);
  Rng f1 = base.fork(1), f2 = base.fork(2);
  EXPECT_NE(f1.next_u64(), f2.next_u64());
  double sum = 0, sq = 0;
  Rng n(3);
  for (int i = 0; i < 20000; ++i) {
    const double x = n.normal();
    sum += x;
    sq += x * x;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sq / 20000, 1.0, 0.05);
}

}  // namespace
}  // namespace grasp::sim
