#pragma once
// A light robot emulator for fleet load tests and benches: each EmulatedRobot speaks the real
// link (BlockingPeer: proto framing + the session handshake) on its own thread, sends JPEG frames
// from two cameras at a fixed rate, answers the host's heartbeats and measures the round trip of
// every frame the host answers (Detections carry the frame's sequence number). HostProcess runs
// `grasp-host serve` as a child process on an ephemeral loopback port.
//
// Lifecycle: EmulatedRobot r(opts); r.start(deadline); ... r.stop(); r.stats().
// Every wait is bounded (the deadline, poll timeouts); nothing is left running after stop() or
// the destructor.
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "grasp/testing/child_process.hpp"

namespace grasp::testing {
class BlockingPeer;
}

namespace grasp::testing::fleet {

using Clock = std::chrono::steady_clock;

// The JPEGs a robot sends (encoded once, shared by every robot).
struct Scene {
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  std::vector<std::uint8_t> effector_jpeg;
  std::vector<std::uint8_t> shelf_jpeg;
};
// A table with a blue and a red block (effector) and a three-shelf unit (shelf). `noise` adds
// per-pixel noise, which makes the JPEG large and slow to decode (the detector-stall robot).
Scene make_scene(std::uint16_t width, std::uint16_t height, bool noise = false);

struct RobotOptions {
  std::string name;
  std::uint16_t port = 0;
  std::vector<std::uint8_t> psk;
  double fps = 10.0;             // frames per second per camera
  bool shelf_camera = true;      // also send shelf frames (two cameras)
  int reconnect_delay_ms = 100;  // after the host dropped the session or a handshake failed
  std::shared_ptr<const Scene> scene;
};

struct RobotStats {
  std::string name;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_answered = 0;     // Detections naming one of this robot's frames
  std::uint64_t sessions = 0;            // successful handshakes
  std::uint64_t connect_failures = 0;    // connect or handshake failed
  std::uint64_t dropped_by_host = 0;     // established sessions the host closed before the end
  std::uint64_t heartbeats = 0;          // from the host
  double max_heartbeat_gap_ms = 0.0;     // longest wait between two host heartbeats in one session
  std::vector<double> rtt_ms;            // frame sent -> its Detections received
  std::vector<std::string> host_errors;  // Error messages from the host (first 8)
  [[nodiscard]] double answered_fraction() const {
    return frames_sent == 0 ? 0.0 : static_cast<double>(frames_answered) / static_cast<double>(frames_sent);
  }
};

class EmulatedRobot {
 public:
  explicit EmulatedRobot(RobotOptions options);
  ~EmulatedRobot();
  EmulatedRobot(const EmulatedRobot&) = delete;
  EmulatedRobot& operator=(const EmulatedRobot&) = delete;

  // Runs on its own thread until stop() or `until`.
  void start(Clock::time_point until);
  void stop();
  // True once the first session is up (for tests that wait for the fleet to be connected).
  [[nodiscard]] bool connected() const { return up_.load(); }
  [[nodiscard]] RobotStats stats() const;  // a copy; complete after stop()

 private:
  void run(Clock::time_point until);
  // One session until the end (true) or until the host closes it (false).
  bool session(BlockingPeer& peer, Clock::time_point until);
  RobotOptions o_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> up_{false};
  std::thread thread_;
  mutable std::mutex mu_;
  RobotStats stats_;
};

// The q-quantile (0..1) of v (nearest rank); 0 for an empty v.
double percentile(std::vector<double> v, double q);

// Resident set size of a process in KiB (/proc/<pid>/status VmRSS), or -1.
long rss_kib(pid_t pid);

// `grasp-host serve --bind 127.0.0.1 --port 0` with a fresh key and the given config file body
// (JSON) in `dir`; start() waits (bounded) for its port file.
class HostProcess {
 public:
  HostProcess(std::string binary, std::filesystem::path dir);
  bool start(const std::string& config_json, const std::vector<std::string>& extra_args, int timeout_ms = 30000);
  [[nodiscard]] std::uint16_t port() const { return port_; }
  [[nodiscard]] pid_t pid() const { return child_ ? child_->pid() : -1; }
  [[nodiscard]] const std::vector<std::uint8_t>& psk() const { return psk_; }
  [[nodiscard]] std::string log() const { return child_ ? child_->log() : std::string(); }
  // SIGTERM and wait (bounded); the exit code, or nullopt if it had to be killed.
  std::optional<int> stop(int timeout_ms = 20000);

 private:
  std::string binary_;
  std::filesystem::path dir_;
  std::vector<std::uint8_t> psk_;
  std::uint16_t port_ = 0;
  std::unique_ptr<ChildProcess> child_;
};

}  // namespace grasp::testing::fleet
