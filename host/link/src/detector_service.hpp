#pragma once
// The host's detector service (private to grasp_host_link): one pool of inference threads that
// every robot session shares.
//
// - Models load once: create() calls the factory once per worker thread, before the server
//   accepts anything, never on the network thread. Each worker owns its Detector (detectors are
//   not thread-safe) and its JPEG decoder.
// - One latest-wins slot per (session, camera): a newer frame of the same camera replaces the
//   waiting one (counted as dropped); a shelf frame never drops the effector frame.
// - Fair: sessions with a waiting frame queue in arrival order; a worker takes the first, and a
//   session goes to the back of the queue after each frame it was served. At most one frame of a
//   session is in inference at a time, so its replies leave in frame order and a robot sending
//   30 fps gets no more turns than one sending 5 fps.
// - Batching: a worker whose detector's max_batch() is B > 1 takes, with the first session's
//   frame, the frames of up to B - 1 further queued sessions that have the same size (w x h in the
//   frame header), in queue order, and runs them in one detect_batch().
// - A stalled detector holds only its worker and the frames it took: its sessions wait (their new
//   frames only replace their slots) while the other workers serve everyone else. The network
//   strand never waits on the service (push() takes a mutex held only for slot bookkeeping).
// - stop() tells the workers nothing new will come, lets each finish the frames it holds and
//   joins them, with no give-up timeout: after it returns no inference is running. A session's
//   RobotSlots is shared, so a frame in inference keeps its session's state alive after close.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "grasp/host_link/server.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/perception/detector.hpp"
#include "grasp/perception/similarity.hpp"
#include "grasp/proto/messages.hpp"
#include "server_counters.hpp"

namespace grasp::host_link::detail {

struct FrameJob {
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> payload;
  std::uint64_t receive_us = 0;
  std::uint32_t shape = 0;  // width << 16 | height from the frame header; 0: unparsable, never batched
};

using Reply = std::variant<proto::DetectionsMsg, proto::ErrorMsg>;

// One robot session's side of the service, shared by the session (network strand) and the
// service's workers.
class RobotSlots {
 public:
  using Deliver = std::function<void(Reply, std::atomic<std::uint64_t>& last_send_us)>;
  RobotSlots(std::string robot_name, Deliver deliver_reply)
      : robot(std::move(robot_name)), deliver(std::move(deliver_reply)) {}

  const std::string robot;
  const Deliver deliver;                       // sends a reply (Session::deliver_reply), on a worker
  std::atomic<std::uint64_t> last_send_us{0};  // the previous reply's encode + write
  std::atomic<std::uint64_t> processed{0}, dropped{0};

 private:
  friend class DetectorService;
  // Guarded by the service's mutex.
  std::array<std::optional<FrameJob>, 2> slots;  // per camera (the payload's first byte)
  std::size_t last_served = 1;
  bool in_flight = false;  // a worker holds one of its frames
  bool queued = false;     // in the service's ready queue
  bool closed = false;
  std::vector<std::uint8_t> spare;  // recycled payload buffer
  // This robot's own lock for the observer: a finished frame is shown only while the session is
  // open (observed_closed false), and close() sets it under the same lock, so the observer's
  // session-down is the last it hears of the session without one robot's observer call holding
  // the service's lock that every worker and push() take.
  std::mutex observer_mu;
  bool observed_closed = false;
  std::shared_ptr<const GoalState> goal;
  std::uint32_t task_id = 0;
  std::vector<std::string> queries;
  std::vector<perception::LabeledBox> goal_boxes;
};

class DetectorService {
 public:
  struct Options {
    std::size_t workers = 1;
    image::DecodeLimits jpeg_limits;
    perception::SimilarityConfig similarity;
  };

  // Makes options.workers detectors (and JPEG decoders); the first failure is the result.
  static Result<std::unique_ptr<DetectorService>> create(const Options& options, const DetectorFactory& factory,
                                                         std::shared_ptr<Counters> counters);
  ~DetectorService();
  DetectorService(const DetectorService&) = delete;
  DetectorService& operator=(const DetectorService&) = delete;

  // Spawns the workers; `observer` (may be null) sees every answered frame, on a worker.
  void start(std::shared_ptr<ServerObserver> observer);
  // Joins every worker after its current frames (no timeout); frames still waiting are dropped.
  void stop() noexcept;

  [[nodiscard]] std::shared_ptr<RobotSlots> open(std::string robot, RobotSlots::Deliver deliver);
  void set_goal(RobotSlots& r, const GoalState& goal, std::uint32_t task_id);
  // Network strand. True when an unserved frame of the same camera was overwritten.
  bool push(const std::shared_ptr<RobotSlots>& r, FrameJob job);
  // The session closed: its waiting frames go, a frame in inference is answered into the void.
  void close(RobotSlots& r);

  [[nodiscard]] std::string_view detector_name() const noexcept;
  [[nodiscard]] std::size_t max_batch() const noexcept;

 private:
  struct Worker;
  struct Taken;
  DetectorService(Options options, std::shared_ptr<Counters> counters);
  void run(Worker& w);
  void take_batch_locked(std::size_t max_batch, std::vector<Taken>& batch);
  void take_locked(const std::shared_ptr<RobotSlots>& r, std::vector<Taken>& batch);
  void release(std::vector<Taken>& batch);
  void serve(Worker& w, std::vector<Taken>& batch);
  void detect_group(Worker& w, std::vector<Taken>& batch, const std::vector<std::size_t>& group);
  void finish(Taken& t);

  Options opt_;
  std::shared_ptr<Counters> counters_;
  std::shared_ptr<ServerObserver> observer_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::mutex mu_;
  std::condition_variable cv_;                     // a session became ready, or stop
  std::condition_variable ready_cv_;               // every worker is idle (start() waits for it)
  std::deque<std::shared_ptr<RobotSlots>> ready_;  // sessions with a waiting frame and none in flight
  std::size_t idle_ = 0;                           // workers waiting for a frame
  bool stop_ = false;
  bool started_ = false;
};

}  // namespace grasp::host_link::detail
