// bench_fleet: 1, 4 and 16 emulated robots (10 frames/s from each of two cameras, 640x480 JPEG)
// against one `grasp-host serve` with the embedded detector, on loopback. Prints, per fleet size,
// the frames served per second and the p50/p99 round trip (frame sent -> its Detections) of
// every robot. Not a timed test: run it by hand (docs/PERFORMANCE.md § Fleet).
//
//   bench_fleet [--seconds S] [--robots 1,4,16] [--host PATH-TO-grasp-host]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grasp/testing/fleet.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/wait.hpp"

namespace {

using namespace grasp::testing;
using namespace grasp::testing::fleet;

const char* kConfig = R"({
  "log_level": "warn",
  "link": { "max_sessions": 32 },
  "detector": "embedded",
  "task": { "instruction": "put the blue objects on the top shelf", "planner": "rules", "fallback_rules": true }
})";

int run_fleet(const std::string& host_bin, int robots, int seconds) {
  TempDir dir;
  HostProcess host(host_bin, dir.path());
  if (!host.start(kConfig, {})) {
    std::fprintf(stderr, "grasp-host serve did not start:\n%s\n", host.log().c_str());
    return 1;
  }
  auto scene = std::make_shared<const Scene>(make_scene(640, 480));
  const auto end = Clock::now() + std::chrono::seconds(seconds + 1);
  std::vector<std::unique_ptr<EmulatedRobot>> fleet;
  for (int i = 0; i < robots; ++i) {
    RobotOptions o;
    o.name = "bench-" + std::to_string(i);
    o.port = host.port();
    o.psk = host.psk();
    o.scene = scene;
    fleet.push_back(std::make_unique<EmulatedRobot>(o));
    fleet.back()->start(end);
  }
  std::this_thread::sleep_until(end);
  std::vector<RobotStats> stats;
  for (auto& r : fleet) {
    r->stop();
    stats.push_back(r->stats());
  }
  (void)host.stop();
  std::uint64_t sent = 0, answered = 0;
  std::vector<double> all;
  for (const auto& s : stats) {
    sent += s.frames_sent;
    answered += s.frames_answered;
    all.insert(all.end(), s.rtt_ms.begin(), s.rtt_ms.end());
  }
  const double span_s = seconds + 1.0;
  std::printf("%2d robots: %6.1f frames/s sent, %6.1f frames/s served (%.0f%%), round trip p50 %.1f ms, p99 %.1f ms\n",
              robots, sent / span_s, answered / span_s, sent ? 100.0 * answered / sent : 0.0, percentile(all, 0.5),
              percentile(all, 0.99));
  for (const auto& s : stats) {
    std::printf("    %-9s served %5.1f/s  p50 %6.1f ms  p99 %6.1f ms  sessions %llu\n", s.name.c_str(),
                s.frames_answered / span_s, percentile(s.rtt_ms, 0.5), percentile(s.rtt_ms, 0.99),
                static_cast<unsigned long long>(s.sessions));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int seconds = 10;
  std::vector<int> sizes{1, 4, 16};
  std::string host_bin = GRASP_HOST_BINARY;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") {
      seconds = std::max(1, std::atoi(argv[i + 1]));
    } else if (a == "--robots") {
      sizes.clear();
      std::stringstream ss(argv[i + 1]);
      for (std::string n; std::getline(ss, n, ',');) sizes.push_back(std::max(1, std::atoi(n.c_str())));
    } else if (a == "--host") {
      host_bin = argv[i + 1];
    } else {
      std::fprintf(stderr, "usage: bench_fleet [--seconds S] [--robots 1,4,16] [--host grasp-host]\n");
      return 2;
    }
  }
  std::printf(
      "bench_fleet: 10 frames/s per camera, 2 cameras, 640x480 JPEG (%zu / %zu bytes), embedded detector, "
      "%d s per fleet size, %u hardware threads\n",
      make_scene(640, 480).effector_jpeg.size(), make_scene(640, 480).shelf_jpeg.size(), seconds,
      std::thread::hardware_concurrency());
  for (int n : sizes) {
    if (int rc = run_fleet(host_bin, n, seconds); rc != 0) return rc;
  }
  return 0;
}
