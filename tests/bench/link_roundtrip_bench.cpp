// Frame round trip over loopback through the real link, and the link's own overhead against a
// raw TCP request/response of the same sizes, in the same run.
//
//   BM_FrameRoundTrip/W/H: capture (a prepared RGB frame) -> JPEG (image::JpegEncoder) ->
//     link::Client::submit_frame -> TCP -> host_link::Server: JPEG decode -> EmbeddedDetector
//     -> Detections reply -> published in the client's detections mailbox. Counters: p50_us,
//     p99_us of the whole trip, and link_p50_us = trip - encode - host decode - host inference
//     (what the link itself costs: framing, CRC, HMAC, both event loops, the worker hand-off,
//     the TCP round trip).
//     The trip ends when the reply is in the mailbox (stamped in the client's on_detections hook,
//     right before publish), because that is where the product's consumer reads it: the
//     firmware's RT loop POLLS the mailbox at its tick (ControlTick::read -> refresh()), nobody is
//     woken. The bench thread is still woken to send the next frame, but that wake-up is not in
//     the figure; woken_p50_us reports the trip up to it (the figure before 2026-12-13 21:00).
//     Inference runs on the server's detector service (one worker, as the default config);
//     mean_batch is the service's frames per detect_batch() call. The session negotiates
//     ChaCha20-Poly1305 tags (PROTOCOL.md F16) as the daemons do; GRASP_BENCH_TAG=hmac makes
//     the client not offer them, for the HMAC-SHA256 figure (counter poly1305 = 1 or 0).
//   BM_RawTcpSameWork/W/H: the same trip without the link: blocking sockets, one thread each
//     side, no framing, crypto, JSON or event loop. The client thread encodes the same frame
//     (image::JpegEncoder) and sends the framed frame's number of bytes (the JPEG first); the
//     server thread decodes it (image::JpegDecoder) and runs its own EmbeddedDetector with
//     the same query, then answers 160 bytes (about a Detections reply) carrying its decode and
//     inference times. raw_p50_us = trip - encode - decode - inference, the same subtraction as
//     link_p50_us. Both ends thus idle, compute and wake exactly as on the link's trip: on this
//     VM waking a CPU that idled for ~1 ms costs several times more than one that idled 20 us.
//   BM_RawTcpRequestResponse/N: the immediate echo (no work at either end): send N bytes, answer
//     160 bytes, at once. The baseline of the figures before 2026-12-14; its CPUs never idle, so
//     it mostly measures the cheapest possible wake-up. Printed for comparison.
//   The ratio link_p50 / raw same-work p50 is printed at the end (goal <= 1.5x) with the p50 at
//   640x480 (goal < 5 ms), and the ratio against the immediate echo beside it.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "grasp/hal/camera.hpp"
#include "grasp/host_link/server.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/link/client.hpp"
#include "grasp/perception/embedded_detector.hpp"
#include "grasp/session/handshake.hpp"
#include "grasp/testing/socket.hpp"
#include "grasp/testing/test_task.hpp"

namespace {

using Clock = std::chrono::steady_clock;
const std::vector<std::uint8_t> kPsk(32, 0x5e);

double us_since(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  // Nearest rank, ties up (the index is never negative, so floor(x + 0.5) rounds it).
  const auto i = static_cast<std::size_t>(std::floor(q * static_cast<double>(v.size() - 1) + 0.5));
  return v[std::min(i, v.size() - 1)];
}

std::map<std::string, double>& results() {
  static std::map<std::string, double> r;
  return r;
}

// A table-top-like frame: grey background, a red box and a blue disc.
std::vector<std::uint8_t> make_rgb(int w, int h) {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 3, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &px[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = p[1] = p[2] = 150;
      if (x > w / 5 && x < w / 5 + w / 8 && y > h / 3 && y < h / 3 + h / 6) {
        p[0] = 210;
        p[1] = 30;
        p[2] = 30;
      }
      const int dx = x - 3 * w / 4, dy = y - h / 2, r = h / 10;
      if (dx * dx + dy * dy < r * r) {
        p[0] = 30;
        p[1] = 40;
        p[2] = 200;
      }
    }
  }
  return px;
}

// As the firmware hands a captured frame to the encoder.
grasp::image::ImageView view_of(const std::vector<std::uint8_t>& rgb, int w, int h) {
  grasp::hal::FrameView frame;
  frame.format = grasp::hal::PixelFormat::kRgb24;
  frame.width = static_cast<std::uint32_t>(w);
  frame.height = static_cast<std::uint32_t>(h);
  frame.planes[0] = rgb.data();
  frame.strides_bytes[0] = static_cast<std::uint32_t>(w * 3);
  return grasp::hal::image_view(frame);
}

std::unique_ptr<grasp::perception::EmbeddedDetector> make_detector() {
  grasp::perception::EmbeddedDetectorConfig cfg;
  cfg.on_warning = [](std::string_view) {};
  return std::move(grasp::perception::EmbeddedDetector::create(cfg)).value();
}

grasp::image::DecodeLimits bench_jpeg_limits() {
  grasp::image::DecodeLimits l;
  l.max_width = 4096;
  l.max_height = 4096;
  l.max_pixels = 4096ULL * 4096ULL;
  return l;
}

// A host server on an ephemeral loopback port with the bench detector; null (and the benchmark
// skipped) when it does not start.
std::unique_ptr<grasp::host_link::Server> start_bench_server(benchmark::State& state) {
  grasp::host_link::ServerConfig sc;
  sc.bind_address = "127.0.0.1";
  sc.port = 0;
  sc.psk = kPsk;
  sc.jpeg_limits = bench_jpeg_limits();
  auto server =
      grasp::host_link::Server::create(sc, []() -> grasp::Result<std::unique_ptr<grasp::perception::Detector>> {
        return std::unique_ptr<grasp::perception::Detector>(make_detector());
      }).value();
  if (!server->start()) {
    state.SkipWithError("server start failed");
    return nullptr;
  }
  server->set_default_task(grasp::testing::red_objects_top_shelf_task(1));
  return server;
}

grasp::link::ClientConfig bench_client_config(std::uint16_t port) {
  grasp::link::ClientConfig cc;
  cc.port = port;
  cc.psk = kPsk;
  cc.robot_name = "bench";
  if (const char* e = std::getenv("GRASP_BENCH_TAG"); e != nullptr && std::string_view(e) == "hmac") {
    std::erase(cc.capabilities, std::string(grasp::session::kCapabilityTagPoly1305));
  }
  return cc;
}

// Waits (10 s at most) until the link is up and the client has the task; false (and the
// benchmark skipped) when it is not.
bool wait_link_up(grasp::link::Client& client, benchmark::State& state) {
  const auto t_up = Clock::now();
  while (!client.status().up || !client.tasks().refresh()) {
    if (us_since(t_up) > 10e6) {
      state.SkipWithError("link did not come up");
      return false;
    }
    std::this_thread::yield();
  }
  return true;
}

// Per-frame samples of a round-trip run, µs.
struct TripSamples {
  std::vector<double> trip, woken, link, enc, recv, dec, inf;
  std::size_t jpeg_bytes = 0, detections = 0;
};

void report_round_trip(benchmark::State& state, const TripSamples& s, const grasp::host_link::ServerStats& ss,
                       bool poly1305, int w, int h) {
  const double p50 = percentile(s.trip, 0.5), p99 = percentile(s.trip, 0.99), lp50 = percentile(s.link, 0.5);
  state.counters["p50_us"] = p50;
  state.counters["p99_us"] = p99;
  state.counters["link_p50_us"] = lp50;
  state.counters["link_p99_us"] = percentile(s.link, 0.99);
  state.counters["woken_p50_us"] = percentile(s.woken, 0.5);
  state.counters["jpeg_bytes"] = static_cast<double>(s.jpeg_bytes);
  state.counters["encode_p50_us"] = percentile(s.enc, 0.5);
  state.counters["host_receive_p50_us"] = percentile(s.recv, 0.5);
  state.counters["host_decode_p50_us"] = percentile(s.dec, 0.5);
  state.counters["host_inference_p50_us"] = percentile(s.inf, 0.5);
  state.counters["detections"] = static_cast<double>(s.detections);
  state.counters["mean_batch"] =
      ss.detector_batches ? static_cast<double>(ss.detector_batch_frames) / ss.detector_batches : 0.0;
  state.counters["poly1305"] = poly1305 ? 1 : 0;
  const std::string key = std::to_string(w) + "x" + std::to_string(h);
  results()["trip_p50_" + key] = p50;
  results()["link_p50_" + key] = lp50;
  results()["bytes_" + key] =
      static_cast<double>(grasp::proto::frame_size(s.jpeg_bytes + grasp::proto::kFrameSubHeaderSize, true));
}

void BM_FrameRoundTrip(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  auto server = start_bench_server(state);
  if (!server) return;
  // The reply wakes this thread through the client's hook (a spinning reader would steal one of
  // the two cores from the link's own threads).
  std::mutex mu;
  std::condition_variable cv;
  std::int64_t replied = -1;
  Clock::time_point published_at{};
  grasp::link::ClientHooks hooks;
  hooks.on_detections = [&](const grasp::link::DetectionUpdate& u) {
    const auto t = Clock::now();  // the client publishes u right after this hook returns
    {
      std::lock_guard<std::mutex> lock(mu);
      replied = u.capture_us;
      published_at = t;
    }
    cv.notify_one();
  };
  auto client = grasp::link::Client::create(bench_client_config(server->port()), hooks).value();
  client->start();
  if (!wait_link_up(*client, state)) return;
  auto encoder = grasp::image::JpegEncoder::create(80).value();
  const auto rgb = make_rgb(w, h);
  const auto frame = view_of(rgb, w, h);

  auto& box = client->detections(grasp::CameraId::kEffector);
  TripSamples s;
  std::int64_t capture = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    ++capture;
    auto jpeg = encoder->encode(frame).value();
    const double encode_us = us_since(t0);
    s.jpeg_bytes = jpeg.size();
    client->submit_frame(grasp::CameraId::kEffector, capture, static_cast<std::uint16_t>(w),
                         static_cast<std::uint16_t>(h), jpeg);
    double total = 0.0;
    {
      std::unique_lock<std::mutex> lock(mu);
      if (!cv.wait_for(lock, std::chrono::seconds(5), [&] { return replied == capture; })) {
        state.SkipWithError("no reply within 5 s");
        return;
      }
      s.woken.push_back(us_since(t0));
      total = std::chrono::duration<double, std::micro>(published_at - t0).count();
    }
    while (!box.refresh() || box.latest().capture_us != capture) {
    }  // published right after the hook returned
    const auto& tm = box.latest().msg.timings;
    s.detections = box.latest().msg.detections.size();
    state.SetIterationTime(total / 1e6);
    s.trip.push_back(total);
    s.link.push_back(total - encode_us - static_cast<double>(tm.decode_us) - static_cast<double>(tm.inference_us));
    s.enc.push_back(encode_us);
    s.recv.push_back(static_cast<double>(tm.receive_us));
    s.dec.push_back(static_cast<double>(tm.decode_us));
    s.inf.push_back(static_cast<double>(tm.inference_us));
  }
  report_round_trip(state, s, server->stats(), client->status().tag == grasp::proto::TagAlgorithm::kChaCha20Poly1305, w,
                    h);
  client->stop();
  server->stop();
}

// Raw TCP request/response of the same sizes, no framing, no crypto, no event loops, over a
// connected loopback pair with TCP_NODELAY on both ends.
using grasp::testing::loopback_pair;
using grasp::testing::read_exact;
using grasp::testing::write_all;

constexpr std::size_t kReplyBytes = 160;  // about a Detections reply with one box

void BM_RawTcpRequestResponse(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto [fd, sfd] = loopback_pair();
  std::thread echo([sfd = sfd, n] {
    std::vector<std::uint8_t> buf(n), reply(kReplyBytes, 0x2a);
    while (read_exact(sfd, buf.data(), n) && write_all(sfd, reply.data(), kReplyBytes)) {
    }
    ::close(sfd);
  });
  std::vector<std::uint8_t> req(n, 0x11), rep(kReplyBytes);
  std::vector<double> rtt;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    write_all(fd, req.data(), n);
    read_exact(fd, rep.data(), kReplyBytes);
    const double us = us_since(t0);
    state.SetIterationTime(us / 1e6);
    rtt.push_back(us);
  }
  ::close(fd);
  echo.join();
  state.counters["p50_us"] = percentile(rtt, 0.5);
  state.counters["p99_us"] = percentile(rtt, 0.99);
  results()["echo_p50_" + std::to_string(n)] = percentile(rtt, 0.5);
}

void BM_RawTcpSameWork(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const auto n = static_cast<std::size_t>(state.range(2));  // the framed frame's size
  const auto [fd, sfd] = loopback_pair();
  auto encoder = grasp::image::JpegEncoder::create(80).value();
  const auto rgb = make_rgb(w, h);
  const auto frame = view_of(rgb, w, h);
  const std::size_t jpeg_size = encoder->encode(frame).value().size();  // deterministic encoder
  std::thread host([sfd = sfd, n, jpeg_size] {
    auto decoder = grasp::image::JpegDecoder::create(bench_jpeg_limits()).value();
    auto detector = make_detector();
    const std::vector<std::string> queries{"red objects"};
    grasp::image::RgbImage image;
    std::vector<std::uint8_t> buf(n), reply(kReplyBytes, 0x2a);
    while (read_exact(sfd, buf.data(), n)) {
      const auto t0 = Clock::now();
      const bool ok = decoder.decode(std::span<const std::uint8_t>(buf.data(), jpeg_size), image).ok();
      const double decode_us = us_since(t0);
      const auto t1 = Clock::now();
      double dets = -1.0;  // -1: the decode or the detector failed (printed in the counters)
      if (ok) {
        const auto found = detector->detect(image, queries);
        if (found) dets = static_cast<double>(found->size());
      }
      const double infer_us = us_since(t1);
      std::memcpy(reply.data(), &decode_us, sizeof(double));
      std::memcpy(reply.data() + 8, &infer_us, sizeof(double));
      std::memcpy(reply.data() + 16, &dets, sizeof(double));
      if (!write_all(sfd, reply.data(), kReplyBytes)) break;
    }
    ::close(sfd);
  });
  std::vector<std::uint8_t> req(n, 0x11), rep(kReplyBytes);
  std::vector<double> share, trip;
  double dets = 0.0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    auto jpeg = encoder->encode(frame).value();
    const double encode_us = us_since(t0);
    std::memcpy(req.data(), jpeg.data(), std::min(jpeg.size(), n));
    write_all(fd, req.data(), n);
    read_exact(fd, rep.data(), kReplyBytes);
    const double total = us_since(t0);
    double decode_us = 0.0, infer_us = 0.0;
    std::memcpy(&decode_us, rep.data(), sizeof(double));
    std::memcpy(&infer_us, rep.data() + 8, sizeof(double));
    std::memcpy(&dets, rep.data() + 16, sizeof(double));
    const double us = total - encode_us - decode_us - infer_us;
    state.SetIterationTime(us / 1e6);
    share.push_back(us);
    trip.push_back(total);
  }
  ::close(fd);
  host.join();
  state.counters["p50_us"] = percentile(share, 0.5);
  state.counters["p99_us"] = percentile(share, 0.99);
  state.counters["trip_p50_us"] = percentile(trip, 0.5);
  state.counters["detections"] = dets;  // the same work as the link's host: 1 box
  results()["raw_p50_" + std::to_string(w) + "x" + std::to_string(h)] = percentile(share, 0.5);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  // The raw baselines send exactly the framed size of each resolution's JPEG (same encoder,
  // same frame), so encode one of each up front. One RunSpecifiedBenchmarks call runs all.
  std::map<std::string, std::int64_t> framed;
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1280, 720}}) {
    const auto rgb = make_rgb(w, h);
    const auto frame = view_of(rgb, w, h);
    auto enc = grasp::image::JpegEncoder::create(80).value();
    const auto jpeg = enc->encode(frame).value();
    const std::string key = std::to_string(w) + "x" + std::to_string(h);
    framed[key] =
        static_cast<std::int64_t>(grasp::proto::frame_size(jpeg.size() + grasp::proto::kFrameSubHeaderSize, true));
    benchmark::RegisterBenchmark(("BM_FrameRoundTrip/" + key).c_str(), BM_FrameRoundTrip)
        ->Args({w, h})
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond)
        ->Iterations(300);
    benchmark::RegisterBenchmark(("BM_RawTcpSameWork/" + key).c_str(), BM_RawTcpSameWork)
        ->Args({w, h, framed[key]})
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond)
        ->Iterations(300);
    benchmark::RegisterBenchmark(("BM_RawTcpRequestResponse/" + key).c_str(), BM_RawTcpRequestResponse)
        ->Arg(framed[key])
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond)
        ->Iterations(300);
  }
  benchmark::RunSpecifiedBenchmarks();
  std::printf("\nsummary (same run):\n");
  const auto& r = results();
  for (const char* key : {"640x480", "1280x720"}) {
    const auto trip = r.find(std::string("trip_p50_") + key);
    if (trip == r.end()) continue;
    const double linkp = r.at(std::string("link_p50_") + key);
    std::printf(
        "  %-9s frame round trip p50 %.0f us%s; link share p50 %.0f us", key, trip->second,
        std::string(key) == "640x480" ? (trip->second < 5000 ? " (goal < 5 ms: met)" : " (goal < 5 ms: MISSED)") : "",
        linkp);
    const auto raw = r.find(std::string("raw_p50_") + key);
    if (raw != r.end() && raw->second > 0) {
      std::printf(" vs raw TCP with the same work %.0f us (%lld B): ratio %.2fx (goal <= 1.5x)", raw->second,
                  static_cast<long long>(framed[key]), linkp / raw->second);
    }
    const auto echo = r.find("echo_p50_" + std::to_string(framed[key]));
    if (echo != r.end() && echo->second > 0) {
      std::printf("; vs the immediate echo %.0f us: %.2fx", echo->second, linkp / echo->second);
    }
    std::printf("\n");
  }
  benchmark::Shutdown();
  return 0;
}
