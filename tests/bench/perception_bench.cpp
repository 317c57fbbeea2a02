// Perception hot paths: tokenizer, caption encoding, embedded detector fps at 640x480 on one
// core, JPEG decode as a ratio to memcpy of the decoded bytes.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstring>
#include <opencv2/core.hpp>

#include "grasp/image/jpeg.hpp"
#include "grasp/perception/embedded_detector.hpp"
#include "grasp/perception/gdino_text.hpp"
#include "synth.hpp"

namespace gp = grasp::perception;
namespace image = grasp::image;

namespace {

// A BERT-like vocabulary big enough that hash lookups are realistic (30k entries like
// bert-base-uncased), with the words the queries use.
const gp::WordPieceTokenizer& tokenizer() {
  static const gp::WordPieceTokenizer tok = [] {
    std::vector<std::string> lines = {"[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", ".", "?"};
    for (const char* w :
         {"blue", "objects", "metal",  "things", "pink",   "bottle", "yellow", "tape", "brown", "block",
          "rect", "prism",   "letter", "t",      "bubble", "wrap",   "the",    "on",   "top",   "shelf"})
      lines.emplace_back(w);
    for (int i = 0; i < 30500; ++i) {
      std::string t = i < 30000 ? "w" : "##";  // built in steps: GCC 12 misfires -Wrestrict on "lit" + str
      t += std::to_string(i);
      lines.push_back(std::move(t));
    }
    return gp::WordPieceTokenizer::from_lines(std::move(lines), "bench").value();
  }();
  return tok;
}

const std::vector<std::string> kQueries = {"blue objects", "metal things", "pink bottle", "yellow tape",
                                           "brown rect prism"};

void BM_TokenizeCaption(benchmark::State& state) {
  const auto& tok = tokenizer();
  const std::string caption = gp::make_caption(kQueries);
  std::vector<std::int64_t> ids;
  for (auto _ : state) {
    ids.clear();
    tok.tokenize_into(caption, ids);
    benchmark::DoNotOptimize(ids.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * caption.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * ids.size()));  // tokens/s
}
BENCHMARK(BM_TokenizeCaption);

void BM_EncodeCaptionWithMasks(benchmark::State& state) {
  const auto& tok = tokenizer();
  gp::EncodedCaption c;
  for (auto _ : state) {
    auto st = gp::encode_caption_into(tok, kQueries, {}, c);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(c.text_token_mask.data());
  }
  state.SetItemsProcessed(state.iterations());  // captions/s
}
BENCHMARK(BM_EncodeCaptionWithMasks);

image::RgbImage sim_frame(int w, int h) {
  using namespace gp::testing;
  cv::Mat m = table(w, h);
  const double s = w / 640.0;
  cv::rectangle(m, cv::Rect(int(100 * s), int(300 * s), int(80 * s), int(80 * s)), {200, 30, 30}, cv::FILLED);
  cv::circle(m, {int(400 * s), int(340 * s)}, int(45 * s), {30, 60, 200}, cv::FILLED, cv::LINE_AA);
  cv::rectangle(m, cv::Rect(int(520 * s), int(180 * s), int(40 * s), int(120 * s)), {240, 120, 170}, cv::FILLED);
  cv::rectangle(m, cv::Rect(int(250 * s), int(120 * s), int(30 * s), int(30 * s)), {230, 210, 40}, cv::FILLED);
  lighting_and_noise(m, 6.0, 1);
  return to_rgb_image(m);
}

// Frames per second of the embedded detector on one core (OpenCV threading off). Args: the
// number of kQueries (1 = blue only; 5 adds metal, pink bottle, yellow tape, brown prism) and the
// scene (0 = coloured primitives on a grey table, 1 = the same plus two metal objects: the grey
// background guard then has work). x_prep is the detect time as a multiple of its unavoidable
// part, downscale + HSV conversion of the same frame, measured in the same process.
void BM_EmbeddedDetector640x480(benchmark::State& state) {
  cv::setNumThreads(0);
  auto img = sim_frame(640, 480);
  if (state.range(1) == 1) {
    cv::Mat m(480, 640, CV_8UC3, img.pixels.data());
    cv::rectangle(m, cv::Rect(60, 80, 50, 130), {186, 190, 198}, cv::FILLED);
    cv::rectangle(m, cv::Rect(300, 420, 160, 20), {168, 172, 178}, cv::FILLED);
  }
  gp::EmbeddedDetectorConfig cfg;
  cfg.on_warning = [](std::string_view) {};
  cfg.on_note = [](std::string_view) {};
  auto det = gp::EmbeddedDetector::create(cfg).value();
  const std::vector<std::string> q(kQueries.begin(), kQueries.begin() + state.range(0));
  std::size_t n = 0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto r = det->detect(img, q);
    n = r->size();
    benchmark::DoNotOptimize(r);
  }
  const double detect_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() /
                           static_cast<double>(state.iterations());
  const cv::Mat src(480, 640, CV_8UC3, img.pixels.data());
  cv::Mat small, hsv;
  const int reps = 300;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) {
    cv::resize(src, small, {160, 120}, 0, 0, cv::INTER_AREA);
    cv::cvtColor(small, hsv, cv::COLOR_RGB2HSV);
    benchmark::DoNotOptimize(hsv.data);
  }
  const double prep_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / reps;
  state.SetItemsProcessed(state.iterations());  // frames/s
  state.counters["queries"] = static_cast<double>(q.size());
  state.counters["detections"] = static_cast<double>(n);
  state.counters["prep_us"] = prep_us;
  state.counters["x_prep"] = detect_us / prep_us;
}
BENCHMARK(BM_EmbeddedDetector640x480)
    ->Args({1, 0})
    ->Args({3, 0})
    ->Args({5, 0})
    ->Args({5, 1})
    ->Unit(benchmark::kMicrosecond);

// Decode time as a multiple of memcpy of the same decoded bytes (same process, same buffers).
void BM_JpegDecode(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0));
  const int h = static_cast<int>(state.range(1));
  const auto jpg = image::encode_jpeg(sim_frame(w, h), 80).value();
  auto dec = image::JpegDecoder::create().value();
  image::RgbImage out;
  if (!dec.decode(jpg, out).ok()) {
    state.SkipWithError("decode failed");
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto st = dec.decode(jpg, out);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(out.pixels.data());
  }
  const double decode_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() /
                           static_cast<double>(state.iterations());
  std::vector<std::uint8_t> copy(out.pixels.size());
  const int reps = 2000;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) {
    std::memcpy(copy.data(), out.pixels.data(), copy.size());
    benchmark::ClobberMemory();
  }
  const double memcpy_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / reps;
  state.SetItemsProcessed(state.iterations());
  state.counters["jpeg_KB"] = static_cast<double>(jpg.size()) / 1024.0;
  state.counters["memcpy_us"] = memcpy_us;
  state.counters["decode_us"] = decode_us;
  state.counters["x_memcpy"] = decode_us / memcpy_us;  // the same-process baseline ratio
}
BENCHMARK(BM_JpegDecode)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
