// Frames/s of the sim cameras, cost of a lockstep tick, and simulated seconds per wall second of
// one scripted episode on each physics engine. Each render benchmark also
// reports x_fill: its time per frame divided by the time to fill the same RGB frame once
// (a same-process baseline, so the ratio is comparable across machines and load). fps is
// per CPU second (Google Benchmark's rate counters use CPU time).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <vector>

#include "grasp/sim/world.hpp"

namespace grasp::sim {
namespace {

World make_world(Level level, std::uint32_t shelf_w, std::uint32_t shelf_h) {
  auto sc = generate_scenario(ScenarioSpec{level, "pink bottle", {}, 7});
  if (!sc) {
    std::fprintf(stderr, "sim_bench: %s\n", sc.error().describe().c_str());
    std::abort();
  }
  WorldConfig cfg;
  cfg.shelf_camera = {shelf_w, shelf_h, 58.0};
  auto w = World::create(cfg, *sc);
  if (!w) {
    std::fprintf(stderr, "sim_bench: %s\n", w.error().describe().c_str());
    std::abort();
  }
  return std::move(*w);
}

// Thread CPU time: the machine is shared, so wall time would measure the neighbours.
double cpu_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double fill_seconds(std::size_t bytes) {
  std::vector<std::uint8_t> buf(bytes);
  const int reps = 200;
  const double t0 = cpu_now_s();
  for (int i = 0; i < reps; ++i) {
    std::memset(buf.data(), i & 0xFF, buf.size());
    benchmark::DoNotOptimize(buf.data());
    benchmark::ClobberMemory();
  }
  return (cpu_now_s() - t0) / reps;
}

void render_bench(benchmark::State& state, CameraId id, Level level, std::uint32_t w, std::uint32_t h) {
  World world = make_world(level, w, h);
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  world.render(id, r, img, &gt);  // warm buffers
  const double fill = fill_seconds(img.pixels.size());
  std::uint64_t tris = 0;
  const double t0 = cpu_now_s();
  for (auto _ : state) {
    const RenderStats s = world.render(id, r, img, &gt);
    tris = s.triangles_drawn;
    benchmark::DoNotOptimize(img.pixels.data());
  }
  const double per_frame = (cpu_now_s() - t0) / static_cast<double>(state.iterations());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["x_fill"] = per_frame / fill;
  state.counters["triangles"] = static_cast<double>(tris);
}

void BM_RenderEffector640x480Hard(benchmark::State& s) { render_bench(s, CameraId::kEffector, Level::kHard, 640, 480); }
void BM_RenderEffector640x480Easy(benchmark::State& s) { render_bench(s, CameraId::kEffector, Level::kEasy, 640, 480); }
void BM_RenderShelf640x480(benchmark::State& s) { render_bench(s, CameraId::kShelf, Level::kHard, 640, 480); }
void BM_RenderShelf1280x720(benchmark::State& s) { render_bench(s, CameraId::kShelf, Level::kHard, 1280, 720); }

void BM_WorldStep20ms(benchmark::State& state) {
  World world = make_world(Level::kHard, 640, 480);
  JointState q = world.joints();
  int i = 0;
  for (auto _ : state) {
    q.yaw_deg = (i++ % 2) ? 20.0 : -20.0;
    world.arm().command_joints(q);
    world.step(20'000);
    benchmark::DoNotOptimize(world.state_hash());
  }
  state.counters["ticks_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// One scripted grasp-and-place episode of a hard scene (approach the target, close, lift, carry
// to the middle shelf, open, return), 20 ms ticks as the firmware loop steps the world, no
// rendering: what the physics engine costs. sim_s_per_wall_s is simulated seconds per wall
// second; sim_s_per_cpu_s the same per CPU second of this thread (the machine is shared).
void episode_bench(benchmark::State& state, Physics physics, double timestep_s = MujocoParams{}.timestep_s) {
  auto sc = generate_scenario(ScenarioSpec{Level::kHard, "yellow tape", {}, 7});
  if (!sc) std::abort();
  WorldConfig cfg;
  cfg.physics = physics;
  cfg.mujoco.timestep_s = timestep_s;
  double sim_s = 0.0, cpu_s = 0.0;
  const auto wall0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const double c0 = cpu_now_s();
    auto w = World::create(cfg, *sc);
    if (!w) {
      std::fprintf(stderr, "sim_bench: %s\n", w.error().describe().c_str());
      std::abort();
    }
    const ObjectState& t = w->objects()[0];
    const Eigen::Vector3d at = t.pose.apply(t.spec->centre_m());
    const ArmGeometry& g = cfg.arm.geometry;
    const std::array<JointState, 6> legs = {
        pose_for_claw(g, at - Eigen::Vector3d(0, 0.10, -0.05), 0, 0, 0, 0),  // in front, above
        pose_for_claw(g, at, 0, 0, 0, 0),                                    // around it
        pose_for_claw(g, at, 0, 0, 0, 1),                                    // close
        pose_for_claw(g, at + Eigen::Vector3d(0, 0, 0.10), 0, 0, 0, 1),      // lift
        pose_for_claw(g, {0.30, 0.54, 0.38}, 0, 0, 0, 1),                    // to the middle shelf
        pose_for_claw(g, {0.30, 0.54, 0.38}, 0, 0, 0, 0),                    // open
    };
    for (const JointState& q : legs) {
      w->arm().command_joints(q);
      for (int k = 0; k < 200; ++k) w->step(20'000);  // 4 s a leg
    }
    benchmark::DoNotOptimize(w->state_hash());
    sim_s += static_cast<double>(w->now_us()) * 1e-6;
    cpu_s += cpu_now_s() - c0;
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  state.counters["sim_s_per_wall_s"] = sim_s / wall_s;
  state.counters["sim_s_per_cpu_s"] = sim_s / cpu_s;
}

void BM_EpisodeKinematic(benchmark::State& s) { episode_bench(s, Physics::kKinematic); }
void BM_EpisodeMujoco(benchmark::State& s) { episode_bench(s, Physics::kMujoco); }
void BM_EpisodeMujoco1ms(benchmark::State& s) { episode_bench(s, Physics::kMujoco, 0.001); }

BENCHMARK(BM_RenderEffector640x480Hard)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderEffector640x480Easy)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderShelf640x480)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderShelf1280x720)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WorldStep20ms)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EpisodeKinematic)->Unit(benchmark::kMillisecond)->Iterations(3);
#ifdef GRASP_HAVE_MUJOCO
BENCHMARK(BM_EpisodeMujoco)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_EpisodeMujoco1ms)->Unit(benchmark::kMillisecond)->Iterations(3);
#endif

}  // namespace
}  // namespace grasp::sim

BENCHMARK_MAIN();
