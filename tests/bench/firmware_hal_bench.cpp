// Each benchmark has a same-process baseline; compare the pairs' times (the ratio is what
// transfers between machines).
#include <benchmark/benchmark.h>
#include <turbojpeg.h>

#include <mutex>
#include <vector>

#include "grasp/hal/camera.hpp"
#include "grasp/hal/latest_box.hpp"
#include "grasp/image/jpeg.hpp"

using namespace grasp::hal;

namespace {

std::vector<std::uint8_t> frame_rgb(int w, int h) {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &px[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = static_cast<std::uint8_t>(x ^ y);
      p[1] = static_cast<std::uint8_t>(x + y);
      p[2] = static_cast<std::uint8_t>(x * 3);
    }
  return px;
}

void BM_JpegEncoderReused(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = w * 3 / 4;
  const auto px = frame_rgb(w, h);
  FrameView f;
  f.format = PixelFormat::kRgb24;
  f.width = static_cast<std::uint32_t>(w);
  f.height = static_cast<std::uint32_t>(h);
  f.planes = {px.data(), nullptr, nullptr};
  f.strides_bytes = {static_cast<std::uint32_t>(w * 3), 0, 0};
  auto enc = grasp::image::JpegEncoder::create(80);
  std::size_t bytes = 0;
  for (auto _ : st) {
    auto j = (*enc)->encode(image_view(f));
    bytes = j->size();
    benchmark::DoNotOptimize(j->data());
  }
  st.counters["jpeg_bytes"] = static_cast<double>(bytes);
}

// Baseline: what a naive encoder does per frame (new handle, library-allocated output).
void BM_JpegFreshHandlePerFrame(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = w * 3 / 4;
  const auto px = frame_rgb(w, h);
  for (auto _ : st) {
    tjhandle t = tjInitCompress();
    unsigned char* out = nullptr;
    unsigned long size = 0;
    tjCompress2(t, px.data(), w, w * 3, h, TJPF_RGB, &out, &size, TJSAMP_420, 80, 0);
    benchmark::DoNotOptimize(out);
    tjFree(out);
    tjDestroy(t);
  }
}

struct Payload {
  std::array<double, 64> v{};
};

void BM_LatestBoxPublishRefresh(benchmark::State& st) {
  LatestBox<Payload> box;
  double x = 0;
  for (auto _ : st) {
    box.back().v[0] = ++x;
    box.publish();
    box.refresh();
    benchmark::DoNotOptimize(box.latest().v[0]);
  }
}

// Baseline: the same hand-over through a mutex-protected slot with a copy out.
void BM_MutexSlotPublishRead(benchmark::State& st) {
  std::mutex mu;
  Payload slot, mine;
  double x = 0;
  for (auto _ : st) {
    {
      std::lock_guard l(mu);
      slot.v[0] = ++x;
    }
    {
      std::lock_guard l(mu);
      mine = slot;
    }
    benchmark::DoNotOptimize(mine.v[0]);
  }
}

}  // namespace

BENCHMARK(BM_JpegEncoderReused)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_JpegFreshHandlePerFrame)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LatestBoxPublishRefresh);
BENCHMARK(BM_MutexSlotPublishRead);
BENCHMARK_MAIN();
