// The fleet load and fault test: N emulated robots (default 16) against one `grasp-host serve`
// (a child process, embedded detector) on loopback for GRASP_FLEET_SECONDS (default 60; ctest
// runs 20), while faults are injected one after another, each in its own window and function:
// a reconnect storm, an unauthenticated flood, a slow-loris peer, a namesake and a detector
// stall. Asserted at the end, for every robot of the fleet: enough of its frames answered, never
// knocked off, its heartbeats on time; for the host: RSS bounded, a robot that arrives during the
// flood gets a session, and a clean exit on SIGTERM.
//
// The detector stall is made from outside, with no test knob in the host: a robot sends
// 1920x1080 noise frames (the largest the config allows, slow to decode and detect) on both
// cameras as fast as its rate allows, so the embedded detector spends its time on them.
//
// Bounded: every thread ends by the run's deadline, each injector caps its count, and the host
// is stopped (SIGTERM, then SIGKILL by ChildProcess) at the end.
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "grasp/proto/messages.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/fleet.hpp"
#include "grasp/testing/socket.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp::testing::fleet {
namespace {

using namespace std::chrono_literals;

// What the fleet must get, whatever is injected.
// Not starved: every robot has at least kMinAnsweredFraction of its frames answered (latest-wins
// slots drop frames by design when the detector is slower than the cameras, so not 100%), and at
// least kMinFairShare of the fleet's median answered fraction (a robot served much worse than the
// others is starved, however fast the machine).
constexpr double kMinAnsweredFraction = 0.25;
constexpr double kMinFairShare = 0.5;
constexpr double kSlowLorisLimitMs = 2000.0 + 1000.0;  // host.json's handshake_timeout_ms, plus a margin
constexpr double kHeartbeatLimitMs = 200.0 * 3;        // host.json below: period x miss limit
constexpr long kMaxRssGrowthKib = 256 * 1024;          // after the warm-up
constexpr long kMaxRssKib = 1536 * 1024;
constexpr int kLateRobotDeadlineMs = 2000;  // a robot arriving during the flood gets in by then

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

std::string log_tail(const std::string& log, std::size_t n) {
  return log.size() <= n ? log : log.substr(log.size() - n);
}

std::string robot_name(int i) { return "fleet-" + std::string(i < 10 ? "0" : "") + std::to_string(i); }

struct Window {
  Clock::time_point from;
  Clock::time_point until;
};

void sleep_until_or(Clock::time_point t, const std::atomic<bool>& stop) {
  while (!stop.load() && Clock::now() < t) std::this_thread::sleep_for(10ms);
}

// ---- injections ----------------------------------------------------------------------------

// Robots that connect, complete the handshake and hang up, as fast as they can.
struct StormResult {
  int cycles = 0;
};
StormResult inject_reconnect_storm(std::uint16_t port, const std::vector<std::uint8_t>& psk, Window w) {
  constexpr int kPeers = 8;
  constexpr int kMaxCyclesPerPeer = 300;
  std::atomic<int> cycles{0};
  std::vector<std::thread> peers;
  for (int p = 0; p < kPeers; ++p) {
    peers.emplace_back([&, p] {
      for (int i = 0; i < kMaxCyclesPerPeer && Clock::now() < w.until; ++i) {
        BlockingPeer peer(psk);
        peer.record = false;
        if (peer.connect(port) && peer.handshake("storm-" + std::to_string(p), false, 2000)) ++cycles;
        peer.close();
      }
    });
  }
  for (auto& t : peers) t.join();
  return StormResult{cycles.load()};
}

// Idle TCP connections that never say Hello, up to kOpen at a time, reopened as the host closes
// them; a robot that arrives one second in must still get a session.
struct FloodResult {
  int connections = 0;
  bool late_robot_in = false;
  double late_robot_wait_ms = -1.0;
};
FloodResult inject_unauthenticated_flood(std::uint16_t port, const std::vector<std::uint8_t>& psk,
                                         std::shared_ptr<const Scene> scene, Window w) {
  constexpr std::size_t kOpen = 128;
  constexpr int kMaxConnections = 5000;
  FloodResult out;
  std::atomic<bool> flood_done{false};
  std::thread late([&] {
    std::this_thread::sleep_until(std::min(w.until, w.from + 1s));
    RobotOptions o;
    o.name = "late-robot";
    o.port = port;
    o.psk = psk;
    o.scene = scene;
    EmulatedRobot r(o);
    const auto t0 = Clock::now();
    r.start(w.until + 2s);
    out.late_robot_in = wait_until([&] { return r.connected(); }, kLateRobotDeadlineMs);
    if (out.late_robot_in)
      out.late_robot_wait_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    r.stop();
  });
  std::vector<int> fds;
  while (Clock::now() < w.until && out.connections < kMaxConnections) {
    while (fds.size() < kOpen && out.connections < kMaxConnections) {
      const int fd = connect_loopback(port);
      if (fd < 0) break;
      fds.push_back(fd);
      ++out.connections;
    }
    std::vector<pollfd> p;
    for (int fd : fds) p.push_back(pollfd{fd, POLLIN, 0});
    (void)::poll(p.data(), p.size(), 20);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if ((p[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      std::uint8_t b[256];
      if (::recv(p[i].fd, b, sizeof b, MSG_DONTWAIT) <= 0) {
        ::close(p[i].fd);
        fds[i] = -1;
      }
    }
    fds.erase(std::remove(fds.begin(), fds.end(), -1), fds.end());
  }
  for (int fd : fds) ::close(fd);
  flood_done.store(true);
  late.join();
  return out;
}

// A peer that sends a valid Hello one byte every 250 ms; how long the host keeps it.
struct SlowLorisResult {
  double held_ms = 0.0;
  bool closed_by_host = false;
};
SlowLorisResult inject_slow_loris(std::uint16_t port, const std::vector<std::uint8_t>& psk, Window w) {
  SlowLorisResult out;
  BlockingPeer peer(psk);
  if (!peer.connect(port)) return out;
  proto::Hello hello{proto::kProtocolVersion, proto::Role::kFirmware, "slow-loris", {}, proto::make_nonce()};
  const std::vector<std::uint8_t> bytes = peer.encode(hello);
  const auto t0 = Clock::now();
  for (std::size_t i = 0; Clock::now() < w.until; i = (i + 1) % bytes.size()) {
    if (!write_all(peer.fd(), &bytes[i], 1)) {
      out.closed_by_host = true;
      break;
    }
    pollfd p{peer.fd(), POLLIN, 0};
    if (::poll(&p, 1, 250) == 1) {
      std::uint8_t b[256];
      if (::recv(peer.fd(), b, sizeof b, MSG_DONTWAIT) <= 0) {
        out.closed_by_host = true;
        break;
      }
    }
  }
  out.held_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return out;
}

// A second robot with a fleet robot's name and the same (shared) key, as two Pis on the shipped
// config would be: it keeps reconnecting like the real client does.
RobotStats inject_namesake(std::uint16_t port, const std::vector<std::uint8_t>& psk, const std::string& name,
                           std::shared_ptr<const Scene> scene, Window w) {
  RobotOptions o;
  o.name = name;
  o.port = port;
  o.psk = psk;
  o.scene = scene;
  EmulatedRobot r(o);
  r.start(w.until);
  std::this_thread::sleep_until(w.until);
  r.stop();
  return r.stats();
}

// The detector stall: large noise frames on both cameras (see the file comment).
RobotStats inject_detector_stall(std::uint16_t port, const std::vector<std::uint8_t>& psk,
                                 std::shared_ptr<const Scene> noise, Window w) {
  RobotOptions o;
  o.name = "stall-robot";
  o.port = port;
  o.psk = psk;
  o.fps = 15.0;
  o.scene = std::move(noise);
  EmulatedRobot r(o);
  r.start(w.until);
  std::this_thread::sleep_until(w.until);
  r.stop();
  return r.stats();
}

// ---- the run ---------------------------------------------------------------------------------

std::string host_config() {
  return R"({
  "log_level": "warn",
  "link": { "max_sessions": 32, "heartbeat_period_ms": 200, "heartbeat_miss_limit": 3,
            "handshake_timeout_ms": 2000, "max_image_width": 1920, "max_image_height": 1080 },
  "detector": "embedded",
  "task": { "instruction": "put the blue objects on the top shelf", "planner": "rules", "fallback_rules": true }
})";
}

TEST(FleetLoad, SixteenRobotsKeepTheirServiceThroughEveryInjectedFault) {
  const int seconds = std::max(10, env_int("GRASP_FLEET_SECONDS", 60));
  const int robots = std::max(1, env_int("GRASP_FLEET_ROBOTS", 16));
  TempDir dir;
  HostProcess host(GRASP_HOST_BINARY, dir.path());
  ASSERT_TRUE(host.start(host_config(), {})) << host.log();

  auto scene = std::make_shared<const Scene>(make_scene(640, 480));
  ASSERT_FALSE(scene->effector_jpeg.empty());
  auto noise = std::make_shared<const Scene>(make_scene(1920, 1080, /*noise=*/true));  // encoded before the clock runs
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::seconds(seconds);
  std::vector<std::unique_ptr<EmulatedRobot>> fleet;
  for (int i = 0; i < robots; ++i) {
    RobotOptions o;
    o.name = robot_name(i);
    o.port = host.port();
    o.psk = host.psk();
    o.scene = scene;
    fleet.push_back(std::make_unique<EmulatedRobot>(o));
    fleet.back()->start(end);
  }
  ASSERT_TRUE(wait_until(
      [&] { return std::all_of(fleet.begin(), fleet.end(), [](auto& r) { return r->connected(); }); }, 10000))
      << "the fleet did not connect\n"
      << host.log();

  // Six equal slices: warm-up, then one fault per slice.
  const auto slice = std::chrono::duration_cast<Clock::duration>(std::chrono::seconds(seconds)) / 6;
  const auto window = [&](int k) { return Window{t0 + slice * k, t0 + slice * (k + 1)}; };
  std::atomic<bool> stop{false};
  StormResult storm;
  FloodResult flood;
  SlowLorisResult loris;
  RobotStats namesake, stall;
  std::vector<std::thread> injectors;
  const auto in_window = [&](int k, auto f) {
    injectors.emplace_back([&, k, f] {
      sleep_until_or(window(k).from, stop);
      f(window(k));
    });
  };
  const std::uint16_t port = host.port();
  const auto psk = host.psk();
  in_window(1, [&](Window w) { storm = inject_reconnect_storm(port, psk, w); });
  in_window(2, [&](Window w) { flood = inject_unauthenticated_flood(port, psk, scene, w); });
  in_window(3, [&](Window w) { loris = inject_slow_loris(port, psk, w); });
  in_window(4, [&](Window w) { namesake = inject_namesake(port, psk, robot_name(0), scene, w); });
  in_window(5, [&](Window w) { stall = inject_detector_stall(port, psk, noise, w); });

  long rss_after_warmup = -1, rss_peak = 0, rss_last = 0;
  while (Clock::now() < end) {
    std::this_thread::sleep_for(500ms);
    const long rss = rss_kib(host.pid());
    if (rss < 0) break;  // the host died: asserted below
    rss_last = rss;
    rss_peak = std::max(rss_peak, rss);
    if (rss_after_warmup < 0 && Clock::now() >= t0 + slice) rss_after_warmup = rss;
  }
  for (auto& t : injectors) t.join();
  std::vector<RobotStats> stats;
  for (auto& r : fleet) {
    r->stop();
    stats.push_back(r->stats());
  }
  const bool host_alive = rss_kib(host.pid()) >= 0;
  const auto exit_code = host.stop();

  std::printf(
      "fleet of %d for %d s: storm %d cycles, flood %d connections (late robot %s after %.0f ms), "
      "slow loris held %.0f ms (closed by host: %s), namesake %llu sessions, stall robot %llu frames sent, "
      "host RSS %ld KiB after warm-up, peak %ld, last %ld\n",
      robots, seconds, storm.cycles, flood.connections, flood.late_robot_in ? "in" : "NOT in", flood.late_robot_wait_ms,
      loris.held_ms, loris.closed_by_host ? "yes" : "no", static_cast<unsigned long long>(namesake.sessions),
      static_cast<unsigned long long>(stall.frames_sent), rss_after_warmup, rss_peak, rss_last);
  for (const auto& s : stats) {
    std::printf(
        "  %s: %llu/%llu frames answered (%.0f%%), p50 %.1f ms p99 %.1f ms, sessions %llu, dropped %llu, "
        "max heartbeat gap %.0f ms%s%s\n",
        s.name.c_str(), static_cast<unsigned long long>(s.frames_answered),
        static_cast<unsigned long long>(s.frames_sent), 100.0 * s.answered_fraction(), percentile(s.rtt_ms, 0.5),
        percentile(s.rtt_ms, 0.99), static_cast<unsigned long long>(s.sessions),
        static_cast<unsigned long long>(s.dropped_by_host), s.max_heartbeat_gap_ms,
        s.host_errors.empty() ? "" : ", host said: ", s.host_errors.empty() ? "" : s.host_errors[0].c_str());
  }

  EXPECT_TRUE(host_alive) << host.log();
  EXPECT_EQ(exit_code, std::optional<int>(0)) << host.log();
  std::vector<double> fractions;
  for (const auto& s : stats) fractions.push_back(s.answered_fraction());
  const double median = percentile(fractions, 0.5);
  for (const auto& s : stats) {
    // No authenticated robot starved.
    EXPECT_GE(s.answered_fraction(), kMinAnsweredFraction) << s.name;
    EXPECT_GE(s.answered_fraction(), kMinFairShare * median) << s.name << " (fleet median " << median << ")";
    // None knocked off by another (the namesake, the storm, the flood).
    EXPECT_EQ(s.sessions, 1u) << s.name;
    EXPECT_EQ(s.dropped_by_host, 0u) << s.name;
    // Every session's heartbeat held.
    EXPECT_GT(s.heartbeats, 0u) << s.name;
    EXPECT_LE(s.max_heartbeat_gap_ms, kHeartbeatLimitMs) << s.name;
  }
  // A peer without the key never keeps an authenticated robot out.
  EXPECT_TRUE(flood.late_robot_in) << "a robot arriving during the unauthenticated flood got no session within "
                                   << kLateRobotDeadlineMs << " ms";
  // A peer that never finishes its Hello is closed at the handshake deadline.
  EXPECT_TRUE(loris.closed_by_host) << "the slow-loris peer was held " << loris.held_ms << " ms";
  EXPECT_LE(loris.held_ms, kSlowLorisLimitMs);
  // The stall robot itself is served (its frames are slow, not refused).
  EXPECT_EQ(stall.sessions, 1u) << "stall robot: " << stall.connect_failures << " failed handshakes, dropped "
                                << stall.dropped_by_host << " times; host log (warnings):\n"
                                << log_tail(host.log(), 3000);
  // Memory bounded.
  EXPECT_LE(rss_peak, kMaxRssKib);
  if (rss_after_warmup > 0) {
    EXPECT_LE(rss_last - rss_after_warmup, kMaxRssGrowthKib);
  }
  EXPECT_GT(storm.cycles, 0);
  EXPECT_GT(flood.connections, 0);
}

}  // namespace
}  // namespace grasp::testing::fleet
