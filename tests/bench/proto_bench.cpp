// Encode+decode throughput of the wire protocol against memcpy of the same bytes.
//   build/host/bench/bench_proto [--benchmark_filter=...]
// Cases: a 60 KB Frame (binary payload: sub-header + JPEG bytes) and a Detections message
// with 50 boxes (JSON), unsigned (tag:0) and signed with HMAC-SHA256 (tag:1, PROTOCOL.md F10)
// or ChaCha20-Poly1305 (tag:2, F16, what a negotiated session uses). Each iteration encodes one
// message into a reused buffer, feeds it to a Decoder and parses it back; bytes processed
// are the frame's bytes on the wire. A summary at the end prints codec MB/s, messages/s and
// the ratio memcpy/codec measured in the same run.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/messages.hpp"

namespace {

using namespace grasp;
using namespace grasp::proto;

std::vector<std::uint8_t> key() { return std::vector<std::uint8_t>(32, 0x5A); }

// 0: unsigned, 1: HMAC-SHA256, 2: ChaCha20-Poly1305.
Encoder make_encoder(std::int64_t tag) {
  EncoderConfig c;
  if (tag != 0) c.psk = key();
  if (tag == 2) c.tag = TagAlgorithm::kChaCha20Poly1305;
  return std::move(Encoder::create(c)).value();
}
Decoder make_decoder(std::int64_t tag) {
  DecoderConfig c;
  if (tag != 0) c.psk = key();
  if (tag == 2) c.tag = TagAlgorithm::kChaCha20Poly1305;
  return std::move(Decoder::create(c)).value();
}

std::vector<std::uint8_t> fake_jpeg(std::size_t n) {
  std::vector<std::uint8_t> j(n);
  std::uint32_t x = 12345;
  for (auto& b : j) {
    x = x * 1664525u + 1013904223u;
    b = static_cast<std::uint8_t>(x >> 24);
  }
  j[0] = 0xFF;
  j[1] = 0xD8;
  return j;
}

DetectionsMsg detections(std::size_t n) {
  DetectionsMsg d;
  d.frame_sequence = 1234;
  d.camera = CameraId::kShelf;
  for (std::size_t i = 0; i < n; ++i) {
    const double f = static_cast<double>(i) / static_cast<double>(n);
    d.detections.push_back(
        Detection{i % 2 ? "blue objects" : "metal things", Box{f, 1.0 - f, 0.0731, 0.1249}, 0.3 + 0.6 * f});
  }
  d.goal_similarity = 0.734;
  d.timings = HostTimings{150, 2900, 38000, 120};
  return d;
}

constexpr std::size_t kJpegBytes = std::size_t{60} * 1000 - kFrameSubHeaderSize;  // 60 KB payload

void BM_Frame60K(benchmark::State& state) {
  const std::int64_t sign = state.range(0);
  const auto jpeg = fake_jpeg(kJpegBytes);
  Encoder enc = make_encoder(sign);
  Decoder dec = make_decoder(sign);
  std::vector<std::uint8_t> wire;
  wire.reserve(frame_size(kJpegBytes + kFrameSubHeaderSize, true));
  std::size_t wire_bytes = 0;
  for (auto _ : state) {
    if (!encode_frame_into(enc, CameraId::kEffector, 1, 640, 480, jpeg, wire).ok()) state.SkipWithError("encode");
    dec.feed(wire);
    auto v = dec.next_view();
    if (!v || !v->ok()) state.SkipWithError("decode");
    auto f = parse_frame_view(v->value().payload);
    if (!f.ok() || f->jpeg.size() != kJpegBytes) state.SkipWithError("parse");
    benchmark::DoNotOptimize(f->jpeg.data());
    wire_bytes = wire.size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * wire_bytes));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["wire_bytes"] = static_cast<double>(wire_bytes);
}

void BM_Detections50(benchmark::State& state) {
  const std::int64_t sign = state.range(0);
  const DetectionsMsg msg = detections(50);
  Encoder enc = make_encoder(sign);
  Decoder dec = make_decoder(sign);
  std::vector<std::uint8_t> wire;
  std::size_t wire_bytes = 0;
  for (auto _ : state) {
    const auto payload = encode_detections(msg);
    if (!enc.encode_into(MessageType::kDetections, payload, wire).ok()) state.SkipWithError("encode");
    dec.feed(wire);
    auto v = dec.next_view();
    if (!v || !v->ok()) state.SkipWithError("decode");
    auto d = parse_detections(v->value().payload);
    if (!d.ok() || d->detections.size() != 50) state.SkipWithError("parse");
    benchmark::DoNotOptimize(d->goal_similarity);
    wire_bytes = wire.size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * wire_bytes));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["wire_bytes"] = static_cast<double>(wire_bytes);
}

// memcpy of exactly the wire bytes of the message above (unsigned frame size).
void BM_Memcpy(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<std::uint8_t> src = fake_jpeg(n);
  std::vector<std::uint8_t> dst(n);
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), n);
    benchmark::DoNotOptimize(dst.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

std::size_t detections_wire_bytes() { return frame_size(encode_detections(detections(50)).size(), false); }

BENCHMARK(BM_Frame60K)->ArgName("tag")->Arg(0)->Arg(1)->Arg(2);
BENCHMARK(BM_Memcpy)->ArgName("bytes")->Arg(static_cast<std::int64_t>(frame_size(kJpegBytes + kFrameSubHeaderSize,
                                                                                 false)));
BENCHMARK(BM_Detections50)->ArgName("tag")->Arg(0)->Arg(1)->Arg(2);
BENCHMARK(BM_Memcpy)->ArgName("bytes")->Arg(static_cast<std::int64_t>(detections_wire_bytes()));

// Console output plus a summary: codec vs memcpy of the same byte count, same run.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      auto c = r.counters;
      rates_[r.benchmark_name()] = {c["bytes_per_second"].value, c["items_per_second"].value};
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const std::string frame_mc =
        "BM_Memcpy/bytes:" + std::to_string(frame_size(kJpegBytes + kFrameSubHeaderSize, false));
    const std::string det_mc = "BM_Memcpy/bytes:" + std::to_string(detections_wire_bytes());
    std::printf("\nsummary (MB = 1e6 bytes; ratio = memcpy throughput / codec throughput, same bytes, same run)\n");
    line("frame 60 KB, unsigned", "BM_Frame60K/tag:0", frame_mc);
    line("frame 60 KB, HMAC-SHA256", "BM_Frame60K/tag:1", frame_mc);
    line("frame 60 KB, Poly1305", "BM_Frame60K/tag:2", frame_mc);
    line("detections x50, unsigned", "BM_Detections50/tag:0", det_mc);
    line("detections x50, HMAC", "BM_Detections50/tag:1", det_mc);
    line("detections x50, Poly1305", "BM_Detections50/tag:2", det_mc);
  }

 private:
  void line(const char* what, const std::string& codec, const std::string& memcpy_name) {
    if (!rates_.count(codec) || !rates_.count(memcpy_name)) return;
    const auto [bps, mps] = rates_[codec];
    const double mc = rates_[memcpy_name].first;
    std::printf("  %-26s %9.1f MB/s %11.0f msg/s   memcpy %9.1f MB/s   ratio %7.1fx\n", what, bps / 1e6, mps, mc / 1e6,
                mc / bps);
  }
  std::map<std::string, std::pair<double, double>> rates_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
