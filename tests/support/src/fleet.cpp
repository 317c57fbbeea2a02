// The fleet emulator: robots that speak the link from threads, and grasp-host serve as a child.
#include "grasp/testing/fleet.hpp"

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <unordered_map>

#include "grasp/image/jpeg.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/testing/blocking_peer.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "grasp/testing/wait.hpp"

namespace grasp::testing::fleet {
namespace {

struct Rgb {
  std::uint8_t r, g, b;
};

void fill_rect(image::RgbImage& img, double x0, double y0, double x1, double y1, Rgb c) {
  const auto px = [&](double f, std::uint32_t n) { return static_cast<std::uint32_t>(std::clamp(f, 0.0, 1.0) * n); };
  for (std::uint32_t y = px(y0, img.height); y < px(y1, img.height); ++y) {
    for (std::uint32_t x = px(x0, img.width); x < px(x1, img.width); ++x) {
      std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(y) * img.width + x) * 3];
      p[0] = c.r;
      p[1] = c.g;
      p[2] = c.b;
    }
  }
}

std::vector<std::uint8_t> jpeg_of(image::RgbImage& img, bool noise, std::uint32_t seed) {
  if (noise) {
    std::minstd_rand rng(seed);
    for (auto& v : img.pixels) v = static_cast<std::uint8_t>(std::clamp(int(v) + int(rng() % 81) - 40, 0, 255));
  }
  auto j = image::encode_jpeg(img, 85);
  return j.ok() ? std::move(*j) : std::vector<std::uint8_t>{};
}

std::uint64_t now_us() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch()).count());
}

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

Scene make_scene(std::uint16_t width, std::uint16_t height, bool noise) {
  Scene s;
  s.width = width;
  s.height = height;
  image::RgbImage img;
  img.resize(width, height);
  std::fill(img.pixels.begin(), img.pixels.end(), std::uint8_t{0});
  fill_rect(img, 0, 0, 1, 1, {150, 140, 120});            // table
  fill_rect(img, 0.30, 0.40, 0.48, 0.62, {30, 60, 200});  // blue block
  fill_rect(img, 0.60, 0.45, 0.72, 0.60, {200, 40, 30});  // red block
  s.effector_jpeg = jpeg_of(img, noise, 1);
  fill_rect(img, 0, 0, 1, 1, {90, 70, 50});  // shelf unit: three boards
  for (double y : {0.32, 0.65, 0.98}) fill_rect(img, 0.02, y - 0.02, 0.98, y, {200, 190, 170});
  fill_rect(img, 0.20, 0.12, 0.30, 0.30, {30, 60, 200});
  s.shelf_jpeg = jpeg_of(img, noise, 2);
  return s;
}

EmulatedRobot::EmulatedRobot(RobotOptions options) : o_(std::move(options)) { stats_.name = o_.name; }

EmulatedRobot::~EmulatedRobot() { stop(); }

void EmulatedRobot::start(Clock::time_point until) {
  stop_.store(false);
  thread_ = std::thread([this, until] { run(until); });
}

void EmulatedRobot::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

RobotStats EmulatedRobot::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void EmulatedRobot::run(Clock::time_point until) {
  const auto done = [&] { return stop_.load() || Clock::now() >= until; };
  while (!done()) {
    auto peer = std::make_unique<BlockingPeer>(o_.psk);
    peer->record = false;  // a long run would keep every byte
    if (!peer->connect(o_.port) || !peer->handshake(o_.name, false, 3000)) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.connect_failures;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(o_.reconnect_delay_ms));
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.sessions;
    }
    up_.store(true);
    if (session(*peer, until)) return;  // ran to the end
    std::this_thread::sleep_for(std::chrono::milliseconds(o_.reconnect_delay_ms));
  }
}

bool EmulatedRobot::session(BlockingPeer& peer, Clock::time_point until) {
  const auto period = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / std::max(0.1, o_.fps)));
  std::unordered_map<std::uint32_t, Clock::time_point> in_flight;  // frame sequence -> sent at
  auto next_send = Clock::now();
  std::optional<Clock::time_point> last_heartbeat;
  for (;;) {
    auto now = Clock::now();
    if (stop_.load() || now >= until) return true;
    if (now >= next_send) {
      const Scene& sc = *o_.scene;
      std::uint32_t n = 0;
      in_flight[peer.send_frame(CameraId::kEffector, now_us(), sc.width, sc.height, sc.effector_jpeg)] = now;
      ++n;
      if (o_.shelf_camera) {
        in_flight[peer.send_frame(CameraId::kShelf, now_us(), sc.width, sc.height, sc.shelf_jpeg)] = now;
        ++n;
      }
      next_send += period;
      if (next_send < now) next_send = now + period;  // fell behind: do not burst
      // Frames the host dropped (latest wins) are never answered: forget them after 5 s.
      for (auto it = in_flight.begin(); it != in_flight.end();) {
        it = ms_between(it->second, now) > 5000.0 ? in_flight.erase(it) : std::next(it);
      }
      std::lock_guard<std::mutex> lock(mu_);
      stats_.frames_sent += n;
    }
    const int wait_ms = static_cast<int>(std::max<std::int64_t>(
        1, std::chrono::duration_cast<std::chrono::milliseconds>(std::min(next_send, until) - Clock::now()).count()));
    auto r = peer.recv(wait_ms);
    if (!r) {
      if (peer.eof()) {
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.dropped_by_host;
        return false;
      }
      continue;
    }
    if (!r->ok()) continue;  // a frame that does not decode: the host's error to count, not ours
    const proto::RawMessage& raw = r->value();
    now = Clock::now();
    switch (raw.header.type) {
      case proto::MessageType::kHeartbeat: {
        (void)peer.send(proto::HeartbeatMsg{now_us()});
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.heartbeats;
        if (last_heartbeat)
          stats_.max_heartbeat_gap_ms = std::max(stats_.max_heartbeat_gap_ms, ms_between(*last_heartbeat, now));
        last_heartbeat = now;
        break;
      }
      case proto::MessageType::kDetections: {
        auto d = proto::parse_detections(raw.payload);
        if (!d.ok()) break;
        auto it = in_flight.find(d->frame_sequence);
        if (it == in_flight.end()) break;
        std::lock_guard<std::mutex> lock(mu_);
        ++stats_.frames_answered;
        stats_.rtt_ms.push_back(ms_between(it->second, now));
        in_flight.erase(it);
        break;
      }
      case proto::MessageType::kError: {
        auto e = proto::parse_error(raw.payload);
        std::lock_guard<std::mutex> lock(mu_);
        if (e.ok() && stats_.host_errors.size() < 8) stats_.host_errors.push_back(e->message);
        break;
      }
      default:
        break;
    }
  }
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

long rss_kib(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

HostProcess::HostProcess(std::string binary, std::filesystem::path dir)
    : binary_(std::move(binary)), dir_(std::move(dir)) {
  std::random_device rd;
  psk_.resize(32);
  for (auto& b : psk_) b = static_cast<std::uint8_t>(rd());
}

bool HostProcess::start(const std::string& config_json, const std::vector<std::string>& extra_args, int timeout_ms) {
  std::ostringstream hex;
  for (std::uint8_t b : psk_) hex << "0123456789abcdef"[b >> 4] << "0123456789abcdef"[b & 15];
  touch(dir_ / "psk", hex.str());
  touch(dir_ / "host.json", config_json);
  std::vector<std::string> argv{
      binary_,  "serve", "--config",    (dir_ / "host.json").string(), "--bind",     "127.0.0.1",
      "--port", "0",     "--port-file", (dir_ / "port").string(),      "--psk-file", (dir_ / "psk").string()};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  child_ = std::make_unique<ChildProcess>(argv, dir_ / "host.log");
  if (!child_->started()) return false;
  const bool listening = wait_until(
      [&] {
        if (child_->wait(0)) return true;  // exited: give up
        const std::string p = read_text(dir_ / "port");
        return !p.empty();
      },
      timeout_ms);
  const std::string p = read_text(dir_ / "port");
  if (!listening || p.empty()) return false;
  port_ = static_cast<std::uint16_t>(std::stoi(p));
  return true;
}

std::optional<int> HostProcess::stop(int timeout_ms) {
  if (!child_) return std::nullopt;
  child_->signal(SIGTERM);
  return child_->wait(timeout_ms);
}

}  // namespace grasp::testing::fleet
