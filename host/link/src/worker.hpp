#pragma once
// The inference side of one robot session (private to grasp_host_link): latest-wins frame slots
// per camera, the session's detector and JPEG decoder, and the rule of who runs inference (the
// session's worker thread, or an I/O pool thread inline).

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "grasp/host_link/server.hpp"
#include "grasp/image/jpeg.hpp"
#include "grasp/perception/detector.hpp"
#include "grasp/perception/similarity.hpp"
#include "grasp/proto/messages.hpp"
#include "server_counters.hpp"

namespace grasp::host_link::detail {

// Detached worker threads are counted so stop() can wait for every one of them.
struct WorkerRegistry {
  std::mutex mu;
  std::condition_variable cv;
  int live = 0;
};

struct FrameJob {
  std::uint32_t sequence = 0;
  std::vector<std::uint8_t> payload;
  std::uint64_t receive_us = 0;
};

using Reply = std::variant<proto::DetectionsMsg, proto::ErrorMsg>;

// How many I/O pool threads may run inference inline at once: io_threads - 1, so at least one
// pool thread is always free for socket I/O, heartbeats and timeouts of every session.
struct InlineBudget {
  std::atomic<int> busy{0};
  int limit = 0;
  bool try_claim() noexcept {
    int b = busy.load(std::memory_order_relaxed);
    while (b < limit) {
      if (busy.compare_exchange_weak(b, b + 1, std::memory_order_acq_rel)) return true;
    }
    return false;
  }
  void release() noexcept { busy.fetch_sub(1, std::memory_order_acq_rel); }
};

// Shared by the session (network strand), its worker thread and, when inference runs inline, the
// I/O pool thread that read the frame; it outlives a closed session until its current frame is
// done. Exactly one runner at a time (`busy`): the detector and decoder are not thread-safe, and
// replies of one session leave in frame order.
struct Worker {
  std::mutex mu;
  std::condition_variable cv;
  // Latest wins per camera: a shelf frame must not drop the effector frame the control loop
  // waits for (or the reverse). Served alternately when both are waiting.
  std::array<std::optional<FrameJob>, 2> slots;
  std::size_t last_served = 1;
  std::vector<std::uint8_t> spare;  // recycled payload buffer
  bool stop = false;
  bool busy = false;  // a runner (the worker thread or an inline pool thread) owns the slots' next frame
  std::shared_ptr<const GoalState> goal;
  std::uint32_t task_id = 0;
  std::vector<std::string> queries;
  std::vector<perception::LabeledBox> goal_boxes;

  std::unique_ptr<perception::Detector> detector;
  std::optional<image::JpegDecoder> jpeg;
  image::RgbImage image;  // decode target, owned by the current runner
  perception::SimilarityConfig similarity;
  std::atomic<std::uint64_t> last_send_us{0};
  std::function<void(Reply)> deliver;  // writes the reply (Session::deliver_reply), on the runner's thread
  std::shared_ptr<Counters> counters;
  std::shared_ptr<ServerObserver> observer;
  std::string robot;
  std::atomic<std::uint64_t> processed{0}, dropped{0}, inlined{0};

  void set_goal(const GoalState& g, std::uint32_t id);

  enum class Route {
    kQueued,   // a runner is busy with this session: it takes the frame when done
    kInline,   // the caller claimed an inline slot of `budget` and must call run_inline()
    kHandOff,  // the worker thread was woken
  };

  // Network strand. `dropped_one`: an unprocessed frame of the same camera was overwritten.
  Route push(FrameJob job, InlineBudget* budget, bool& dropped_one);
  void shutdown();
  // Dedicated worker thread: the fallback when no inline slot is free (and the only runner with
  // io_threads = 1).
  void run();
  // An I/O pool thread that claimed an inline slot in push(): serve this session's frames until
  // its slots are empty, then give the slot back. Frames arriving meanwhile are read by the other
  // pool threads and only replace the latest-frame slots (counted as dropped when overwritten).
  void run_inline(InlineBudget& budget);

  // Decode -> detect -> goal similarity for one frame: the reply to send.
  Reply process(const FrameJob& job, image::RgbImage& image, const std::shared_ptr<const GoalState>& g,
                std::uint32_t id, const std::vector<std::string>& q, const std::vector<perception::LabeledBox>& boxes);

 private:
  struct Taken {
    FrameJob job;
    std::shared_ptr<const GoalState> goal;
    std::uint32_t id = 0;
    std::vector<std::string> queries;
    std::vector<perception::LabeledBox> boxes;
  };

  // mu held, a slot is full.
  void take_locked(Taken& t);
  // busy held by the caller. Processes `t`, then every frame that arrived meanwhile; clears busy
  // when the slots are empty. False when stopped.
  bool serve_until_empty(Taken& t, bool inline_runner = false);
};

}  // namespace grasp::host_link::detail
