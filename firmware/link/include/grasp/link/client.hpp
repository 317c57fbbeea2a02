#pragma once
// The firmware's link to grasp-host: one TCP connection, kept alive and re-established.
//
// Lifecycle: create(config) -> start() (spawns the link thread, which owns an io_context and
// connects, handshakes, streams, heartbeats and reconnects by itself) -> stop() (closes the
// socket and joins the thread; also done by the destructor). Not restartable after stop().
//
// Nothing on the link thread throws by design. If something does, the exception ends that run of
// the io_context, not the process: the link goes down (on_link_change(false): the loop holds),
// the connection is dropped, and the thread runs again after a delay that doubles from
// thread_restart_delay_ms up to thread_restart_max_delay_ms, then reconnects. After
// max_thread_restarts exceptions with no session in between, the link stays down for good (logged).
//
// Threads and what each may call:
//   - the capture/encode thread (ONE producer): submit_frame(). When the link thread is idle
//     (a try_lock, never a wait) and no older frame is pending, it frames the JPEG and writes it
//     with one non-blocking send() itself (no wake-up of the link thread; the link thread
//     finishes a partial write). Otherwise it copies the JPEG into a per-camera latest-wins slot
//     for the link thread. Either way it never waits for the network. A frame still unsent when
//     the next one for the same camera arrives is dropped and counted.
//   - the RT loop thread (ONE reader): detections(cam).refresh()/latest(), tasks().refresh()/
//     latest(), status(). All RT-safe: no allocation, no lock.
//   - any thread: submit_telemetry() (latest wins; takes a short mutex, so not from the RT
//     loop), stats().
// The link thread never touches the RT loop's state; the two meet only in LatestBox mailboxes
// and atomics.
//
// Times: capture_us, received_us and status().last_rx_us are on ClientConfig::now_us's
// timeline (default CLOCK_MONOTONIC, the same as hal::SteadyClock), so the loop can compute
// detection ages directly.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "grasp/hal/latest_box.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/session/backoff.hpp"
#include "grasp/session/watchdog.hpp"

namespace grasp::link {

struct ClientConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 7700;
  std::string robot_name = "grasp-pi";
  std::vector<std::uint8_t> psk;  // >= proto::kMinPskSize bytes; empty only with allow_unsigned
  bool allow_unsigned = false;
  // "tag.chacha20-poly1305": offer F16 tags (handshake.hpp); drop it to force HMAC-SHA256.
  std::vector<std::string> capabilities = {"frames.jpeg", "tasks", "telemetry", "tag.chacha20-poly1305"};
  std::uint8_t link_id = 1;
  session::HeartbeatConfig heartbeat;
  session::BackoffConfig backoff;
  std::int64_t connect_timeout_ms = 2'000;    // TCP connect
  std::int64_t handshake_timeout_ms = 2'000;  // Hello sent -> HelloAck received
  std::uint32_t max_payload = proto::kDefaultMaxPayload;
  int max_errors_per_connection = 16;    // decode/auth errors before the client drops the connection
  std::function<std::int64_t()> now_us;  // default: CLOCK_MONOTONIC in µs
  std::function<double()> uniform01;     // jitter source in [0,1); default: a seeded mt19937
  int max_thread_restarts = 10;          // in a row, without a session in between
  std::int64_t thread_restart_delay_ms = 100;
  std::int64_t thread_restart_max_delay_ms = 5'000;
};

struct DetectionUpdate;
struct TaskUpdate;

// Optional hooks, called on the link thread right after the mailbox was published (the daemon
// converts into the RT loop's own mailboxes there). They must not block.
struct ClientHooks {
  std::function<void(const DetectionUpdate&)> on_detections;
  std::function<void(const TaskUpdate&)> on_task;
  std::function<void(bool up)> on_link_change;
};

// Names the offending key, e.g. "link.port: must be in [1, 65535], got 0".
Status validate(const ClientConfig& cfg);

// Detections for one camera, as the RT loop reads them.
struct DetectionUpdate {
  std::int64_t capture_us = -1;   // capture time of the frame they were computed on; -1: unknown
  std::int64_t received_us = -1;  // when the reply arrived
  proto::DetectionsMsg msg;
};

struct TaskUpdate {
  std::uint64_t generation = 0;  // increments per received Task (0: none yet)
  proto::TaskMsg task;
};

struct LinkStatus {
  bool up = false;               // handshake done and heartbeats arriving
  std::int64_t last_rx_us = -1;  // last authenticated message; -1: never
  std::uint64_t sessions = 0;    // completed handshakes so far (reconnects = sessions - 1)
  proto::TagAlgorithm tag = proto::TagAlgorithm::kHmacSha256;  // negotiated by the last handshake
  bool failed = false;  // the link thread gave up (max_thread_restarts): down until the process restarts
};

struct ClientStats {
  std::uint64_t connect_attempts = 0;
  std::uint64_t connect_failures = 0;
  std::uint64_t handshake_failures = 0;
  std::uint64_t sessions = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t heartbeat_timeouts = 0;
  std::uint64_t frames_submitted = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;  // overwritten in the send slot before they could be sent
  std::uint64_t detections_received = 0;
  std::uint64_t tasks_received = 0;
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t heartbeats_received = 0;
  std::uint64_t errors_received = 0;  // Error messages from the host
  std::uint64_t decode_errors = 0;    // framing/auth/replay/parse errors on received bytes
  std::uint64_t bytes_sent = 0;
  std::uint64_t bytes_received = 0;
  std::uint64_t thread_restarts = 0;  // the link thread ran again after an exception
};

class Client {
 public:
  static Result<std::unique_ptr<Client>> create(ClientConfig config, ClientHooks hooks = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  void start();
  void stop() noexcept;

  // Producer thread. Copies `jpeg`; returns false when the link is down (the frame is not
  // kept: frames are only useful fresh) or the arguments are invalid.
  bool submit_frame(CameraId camera, std::int64_t capture_us, std::uint16_t width, std::uint16_t height,
                    std::span<const std::uint8_t> jpeg);
  // Any non-RT thread. Sent when the link is up; a newer one replaces an unsent one.
  void submit_telemetry(const proto::TelemetryMsg& telemetry);
  // True while the last submitted telemetry waits for the link thread (it goes out with the
  // next heartbeat): a daemon that stops on DONE waits for this so the host sees DONE.
  [[nodiscard]] bool telemetry_pending() const;

  // RT reader.
  hal::LatestBox<DetectionUpdate>& detections(CameraId camera) noexcept;
  hal::LatestBox<TaskUpdate>& tasks() noexcept;
  [[nodiscard]] LinkStatus status() const noexcept;

  [[nodiscard]] ClientStats stats() const;
  [[nodiscard]] const ClientConfig& config() const noexcept;

  // Test hook: makes a handler on the link thread throw std::runtime_error(what), as a bug would.
  void inject_thread_fault_for_test(const std::string& what);

 private:
  struct Impl;
  explicit Client(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp::link
