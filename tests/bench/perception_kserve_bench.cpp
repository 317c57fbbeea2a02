// Round trip per frame of the "kserve" detector through the KServe v2 twin
// (tests/support/kserve_twin.py, python3-torch) against the in-process libtorch backend, on the
// same tiny model at the default export canvas (1333x800, L=16), in the same run. The tiny
// model's forward is nearly free, so the difference is the protocol's cost: encoding, the HTTP
// round trip of a 16 MB request and a 0.9 MB reply over loopback, the twin's decoding (Python,
// slower than Triton's C++), and parsing.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "grasp/kserve/kserve_detector.hpp"
#include "grasp/perception/gdino.hpp"
#include "grasp/testing/child_process.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/wait.hpp"

namespace gp = grasp::perception;
namespace image = grasp::image;

namespace {

const std::filesystem::path kTinyDir = GRASP_TINY_GDINO_DIR;
std::string g_url;

image::RgbImage frame() {
  image::RgbImage img;
  img.resize(640, 480);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(i * 31);
  return img;
}

const std::vector<std::string> kQueries = {"bright ball", "dim cube", "pink bottle", "metal things"};

void BM_InProcessGdino(benchmark::State& state) {
  gp::GdinoConfig cfg;
  cfg.model = kTinyDir / "tiny_gdino.pt";
  cfg.vocab = kTinyDir / "vocab.txt";
  cfg.text_length = 16;
  auto det = gp::GdinoDetector::create(cfg);
  if (!det) {
    state.SkipWithError(det.error().message.c_str());
    return;
  }
  const auto img = frame();
  double pre = 0, fwd = 0, post = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize((*det)->detect(img, kQueries));
    const auto& t = (*det)->last_timings();
    pre += t.preprocess_us;
    fwd += t.forward_us;
    post += t.postprocess_us;
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["pre_us"] = pre / n;
  state.counters["forward_us"] = fwd / n;
  state.counters["post_us"] = post / n;
}
BENCHMARK(BM_InProcessGdino)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_KserveRoundTrip(benchmark::State& state) {
  gp::KserveConfig cfg;
  cfg.url = g_url;
  cfg.model = "tiny_gdino";
  cfg.vocab = kTinyDir / "vocab.txt";
  cfg.timeout_ms = 30000;
  auto det = grasp::kserve::KserveDetector::create(cfg);
  if (!det) {
    state.SkipWithError(det.error().message.c_str());
    return;
  }
  const auto img = frame();
  double pre = 0, rtt = 0, post = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize((*det)->detect(img, kQueries));
    const auto& t = (*det)->last_timings();
    pre += t.preprocess_us;
    rtt += t.round_trip_us;
    post += t.postprocess_us;
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["pre_us"] = pre / n;
  state.counters["round_trip_us"] = rtt / n;
  state.counters["post_us"] = post / n;
}
BENCHMARK(BM_KserveRoundTrip)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  grasp::testing::TempDir dir;
  const auto port_file = dir.path() / "port";
  grasp::testing::ChildProcess twin({GRASP_SYSTEM_PYTHON, GRASP_KSERVE_TWIN, "--model-repository",
                                     (kTinyDir / "triton_bench").string(), "--port-file", port_file.string()},
                                    dir.path() / "twin.log");
  if (!twin.started() || !grasp::testing::wait_until([&] { return std::filesystem::exists(port_file); }, 60000)) {
    std::fprintf(stderr, "bench_perception_kserve: the KServe twin did not start:\n%s\n", twin.log().c_str());
    return 1;
  }
  int port = 0;
  std::ifstream(port_file) >> port;
  g_url = "http://127.0.0.1:" + std::to_string(port);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
