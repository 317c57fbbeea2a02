// GroundingDINO pre- + post-processing cost against the tiny TorchScript model's forward.
// The tiny model's forward is nearly free, so the fraction here is an upper bound on our
// overhead; the absolute pre/post figures are what to compare with a real model's forward
// (hundreds of ms to seconds on CPU).
#include <benchmark/benchmark.h>

#include "grasp/perception/gdino.hpp"

namespace gp = grasp::perception;
namespace image = grasp::image;

namespace {

void BM_GdinoPrePostVsForward(benchmark::State& state) {
  gp::GdinoConfig cfg;
  cfg.model = std::string(GRASP_TINY_GDINO_DIR) + "/tiny_gdino.pt";
  cfg.vocab = std::string(GRASP_TINY_GDINO_DIR) + "/vocab.txt";
  cfg.input_width = 1333;  // the default export canvas (a 640x480 frame fills 1066x800 of it)
  cfg.input_height = 800;
  auto det = gp::GdinoDetector::create(cfg);
  if (!det) {
    state.SkipWithError(det.error().message.c_str());
    return;
  }
  image::RgbImage img;
  img.resize(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(i * 31);
  const std::vector<std::string> q = {"bright ball", "dim cube", "pink bottle", "metal things"};
  double pre = 0, fwd = 0, post = 0;
  for (auto _ : state) {
    auto r = (*det)->detect(img, q);
    benchmark::DoNotOptimize(r);
    const auto& t = (*det)->last_timings();
    pre += t.preprocess_us;
    fwd += t.forward_us;
    post += t.postprocess_us;
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["pre_us"] = pre / n;
  state.counters["post_us"] = post / n;
  state.counters["pre_post_us"] = (pre + post) / n;
  state.counters["tiny_forward_us"] = fwd / n;
  state.counters["pre_post_over_forward"] = (pre + post) / fwd;
}
BENCHMARK(BM_GdinoPrePostVsForward)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
