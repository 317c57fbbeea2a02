#pragma once
// grasp-host's link server: many robots at once, one isolated session per connection.
//
// Lifecycle: create(config, detector_factory) (validates, and makes the detectors: models load
// here, once) -> start() (binds, listens, spawns the network and inference threads) -> ... ->
// stop() (closes every session, joins every thread; also the destructor).
//
// Threads: io_threads network threads (default 1) run one io_context. All socket I/O, framing,
// authentication, heartbeats and timeouts of every session run serialized on one strand (as on a
// single network thread). Inference runs on the detector service, detector_workers threads
// shared by every robot, each with its own Detector (made by the factory in create()) and JPEG
// decoder. Each robot session has one latest-wins slot per camera there; sessions with a waiting
// frame are served round robin, and a backend whose max_batch() > 1 gets frames of several robots
// of one size in one detect_batch(). When inference is slower than the frame rate the newest frame
// wins and the overwritten ones are counted as dropped. The network strand never waits for
// inference, so a slow or stalled detector never delays a heartbeat; with detector_workers > 1 it
// delays only the frames it holds. Operator connections (Hello with role "host" and capability
// "operator") only carry Tasks to a named robot.
//
// Per frame (a service worker): decode the JPEG (bounded dimensions) -> detect with the session's
// current queries (its task's group queries) -> for shelf frames, the goal similarity S against the
// session's goal -> Detections{frame_sequence, detections, S, timings}. A corrupt JPEG gets an
// Error reply and the session goes on.
//
// Observer (optional, set before start()): sees every frame the server answered and every robot
// Telemetry, for recording a task report (grasp-host serve --report). on_frame runs on the
// detector service's worker that answered the frame, right after its reply was made (before it is
// sent); on_telemetry, on_session_up/down and on_task on the network strand: an observer must be
// thread-safe and quick, because it delays that worker's next frames (or every robot's I/O). The
// JPEG bytes are only valid during the call.
//
// Identity: every robot holds its own key and operators the operator key (cfg.keys); a Hello is
// checked against the key its role and name hold. Names: a Hello claiming the name of a live
// robot is refused with name_in_use ("robot name 'X' is already connected from ADDR"); it takes the
// name over only once the old session's watchdog declared it dead (heartbeat.miss_limit periods
// without a message). Admission: connections in the handshake are capped apart from sessions
// (max_pending, max_pending_per_address; a new connection evicts the oldest unverified one).
//
// Faults, each counted in ServerStats: framing/auth/replay errors (a session is closed on any
// error before its handshake completed, and after max_errors_per_session afterwards), a
// handshake not completed within handshake_timeout_ms, a frame that started arriving but did not
// complete within frame_timeout_ms (slow-loris), no message for heartbeat.miss_limit periods.
// public methods are thread-safe.

#include <array>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "grasp/image/jpeg.hpp"
#include "grasp/perception/detector.hpp"
#include "grasp/perception/similarity.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/session/keys.hpp"
#include "grasp/session/watchdog.hpp"

namespace grasp::host_link {

class Session;  // src/session.hpp

struct ServerConfig {
  std::string bind_address = "0.0.0.0";
  std::uint16_t port = 7700;  // 0: an ephemeral port (tests); see Server::port()
  std::string name = "grasp-host";
  // Who holds which key (per-robot keys + the operator key; session/keys.hpp). Left unsigned,
  // `psk` is the one key of every robot and operator (the compatibility mode).
  session::KeyRing keys;
  std::vector<std::uint8_t> psk;  // >= proto::kMinPskSize bytes; with `keys` unsigned, empty only with allow_unsigned
  bool allow_unsigned = false;
  std::size_t max_sessions = 16;  // authenticated sessions (robots + operators); beyond: refused with an Error
  // Connections still in the handshake, capped apart from sessions (session/admission.hpp has the
  // eviction rule and why a peer without a key cannot keep a robot out).
  std::size_t max_pending = 32;
  std::size_t max_pending_per_address = 4;
  session::HeartbeatConfig heartbeat;
  std::int64_t handshake_timeout_ms = 500;  // accept -> session up; also the pending connections' deadline
  std::int64_t frame_timeout_ms = 2'000;    // a started frame must complete within this
  std::uint32_t max_payload = proto::kDefaultMaxPayload;
  int max_errors_per_session = 8;
  // Network threads running the one strand, [1, 64]. They never run inference.
  std::size_t io_threads = 1;
  // Inference threads of the detector service, [1, 64]; one Detector (one model copy) each, made
  // by the factory in Server::create.
  std::size_t detector_workers = 1;
  image::DecodeLimits jpeg_limits{1920, 1080, 1920ULL * 1080ULL, 4u << 20, false};
  perception::SimilarityConfig similarity;
};

// Names the offending key: "link.max_sessions: must be in [1, 1024], got 0".
Status validate(const ServerConfig& cfg);

// One Detector per detector service worker (Detectors are not thread-safe), called
// detector_workers times by Server::create, never on the network thread.
using DetectorFactory = std::function<Result<std::unique_ptr<perception::Detector>>()>;

// One answered frame, as the observer sees it.
struct FrameRecord {
  const std::string& robot;
  std::uint32_t task_id = 0;          // the robot's current task (0: none)
  const proto::FrameView& frame;      // camera, capture time, size and JPEG bytes
  const proto::DetectionsMsg& reply;  // what the robot is sent: detections, S, timings
};

class ServerObserver {
 public:
  virtual ~ServerObserver() = default;
  virtual void on_frame(const FrameRecord& record) noexcept = 0;
  virtual void on_telemetry(const std::string& robot, const proto::TelemetryMsg& telemetry) noexcept = 0;
  // A robot's session came up (its handshake completed) / went down (`why`). Network strand.
  virtual void on_session_up(const std::string& robot) noexcept { (void)robot; }
  virtual void on_session_down(const std::string& robot, const std::string& why) noexcept {
    (void)robot;
    (void)why;
  }
  // A task was sent to a robot (network strand).
  virtual void on_task(const std::string& robot, const proto::TaskMsg& task) noexcept {
    (void)robot;
    (void)task;
  }
};

struct ServerStats {
  std::uint64_t connections_accepted = 0;
  std::uint64_t connections_refused = 0;     // a verified Hello over max_sessions
  std::uint64_t pending_connections = 0;     // now in the handshake (gauge)
  std::uint64_t pending_evicted = 0;         // unverified pending connections closed for a newer one
  std::uint64_t pending_refused = 0;         // new connections refused: every pending one held a verified Hello
  std::uint64_t authenticated_sessions = 0;  // now past a verified Hello (gauge; counts against max_sessions)
  std::uint64_t names_in_use_refused = 0;    // a Hello claiming the name of a live robot
  std::uint64_t dead_sessions_replaced = 0;  // a namesake took over after the old session's watchdog declared it dead
  std::uint64_t sessions_up = 0;             // handshakes completed (robots + operators)
  std::uint64_t sessions_closed = 0;
  std::uint64_t active_connections = 0;
  std::uint64_t live_session_objects = 0;  // sessions not yet destroyed (memory bound check)
  std::uint64_t handshake_failures = 0;
  std::uint64_t handshake_timeouts = 0;
  std::uint64_t slow_peer_timeouts = 0;
  std::uint64_t heartbeat_timeouts = 0;
  std::uint64_t protocol_errors = 0;  // all decode/auth/replay/parse errors
  std::array<std::uint64_t, 32> errors_by_code{};
  std::uint64_t frames_received = 0;
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_handed_off = 0;  // frames that found a detector worker idle and woke it
  std::uint64_t frames_dropped = 0;     // overwritten in a session's latest-frame slot
  std::uint64_t frames_late = 0;        // of frames_processed, done after their session closed (no reply, not observed)
  std::uint64_t detector_workers = 0;   // detector service threads running (a gauge)
  std::uint64_t detector_batches = 0;   // detect_batch() calls (one per batch of frames of one size)
  std::uint64_t detector_batch_frames = 0;  // frames in those calls: / detector_batches = mean batch
  std::uint64_t jpeg_errors = 0;
  std::uint64_t detector_errors = 0;
  std::uint64_t detections_sent = 0;
  std::uint64_t tasks_sent = 0;
  std::uint64_t operator_tasks = 0;
  std::uint64_t telemetry_received = 0;

  [[nodiscard]] std::uint64_t errors(ErrorCode code) const noexcept {
    const auto i = static_cast<std::size_t>(code);
    return i < errors_by_code.size() ? errors_by_code[i] : 0;
  }
};

struct SessionInfo {
  std::string robot;
  bool operator_connection = false;
  bool up = false;
  std::uint64_t frames_received = 0;
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_dropped = 0;
  std::uint64_t detections_sent = 0;
  std::uint64_t errors = 0;
  std::uint32_t task_id = 0;                                   // 0: no task
  std::string fsm_state;                                       // from the robot's last Telemetry
  proto::TagAlgorithm tag = proto::TagAlgorithm::kHmacSha256;  // negotiated in the handshake
};

class Server {
 public:
  static Result<std::unique_ptr<Server>> create(ServerConfig config, DetectorFactory detectors);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Before start(); nullptr = none.
  void set_observer(std::shared_ptr<ServerObserver> observer);
  Status start();
  void stop() noexcept;
  [[nodiscard]] std::uint16_t port() const noexcept;  // the bound port, after start()

  // The task every robot gets when its session comes up (and now, if connected).
  void set_default_task(proto::TaskMsg task);
  // Sends `task` to robot `robot` (kNotFound when it is not connected) and keeps it as that
  // robot's task for later reconnects.
  std::future<Status> send_task(std::string robot, proto::TaskMsg task);

  [[nodiscard]] ServerStats stats() const;
  [[nodiscard]] std::vector<SessionInfo> sessions() const;

 private:
  friend class Session;
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

}  // namespace grasp::host_link
