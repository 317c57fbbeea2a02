#include "worker.hpp"

#include <span>
#include <unordered_set>

namespace grasp::host_link::detail {

void Worker::set_goal(const GoalState& g, std::uint32_t id) {
  auto shared = std::make_shared<const GoalState>(g);
  std::vector<std::string> q;
  std::unordered_set<std::string> seen;
  for (const auto& grp : g.groups) {
    if (!grp.query.empty() && seen.insert(grp.query).second) q.push_back(grp.query);
  }
  auto boxes = perception::goal_boxes(g);
  std::lock_guard<std::mutex> lock(mu);
  goal = std::move(shared);
  task_id = id;
  queries = std::move(q);
  goal_boxes = std::move(boxes);
}

Worker::Route Worker::push(FrameJob job, InlineBudget* budget, bool& dropped_one) {
  // The camera is the payload's first byte; anything else is the runner's parse error to report.
  const std::size_t cam = !job.payload.empty() && job.payload[0] == 1 ? 1 : 0;
  dropped_one = false;
  {
    std::lock_guard<std::mutex> lock(mu);
    auto& slot = slots[cam];
    if (slot) {
      dropped_one = true;
      spare.swap(slot->payload);
    }
    slot = std::move(job);
    if (busy) return Route::kQueued;
    if (budget != nullptr && budget->try_claim()) {
      busy = true;
      return Route::kInline;
    }
  }
  cv.notify_one();
  return Route::kHandOff;
}

void Worker::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu);
    stop = true;
  }
  cv.notify_one();
}

void Worker::run() {
  for (;;) {
    Taken t;
    {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait(lock, [&] { return stop || (!busy && (slots[0].has_value() || slots[1].has_value())); });
      if (stop) return;
      busy = true;
      take_locked(t);
    }
    if (!serve_until_empty(t)) return;
  }
}

void Worker::run_inline(InlineBudget& budget) {
  Taken t;
  bool have = false;
  {
    std::lock_guard<std::mutex> lock(mu);
    if (!stop && (slots[0] || slots[1])) {
      take_locked(t);
      have = true;
    } else {
      busy = false;
    }
  }
  if (have) serve_until_empty(t, /*inline_runner=*/true);
  budget.release();
}

void Worker::take_locked(Taken& t) {
  const std::size_t other = 1 - last_served;
  const std::size_t pick = slots[other].has_value() ? other : last_served;
  last_served = pick;
  t.job = std::move(*slots[pick]);
  slots[pick].reset();
  t.goal = goal;
  t.id = task_id;
  t.queries = queries;
  t.boxes = goal_boxes;
}

bool Worker::serve_until_empty(Taken& t, bool inline_runner) {
  for (;;) {
    Reply reply = process(t.job, image, t.goal, t.id, t.queries, t.boxes);
    // Counted before the reply leaves: whoever sees the reply sees the count.
    processed.fetch_add(1, std::memory_order_relaxed);
    counters->add(&ServerStats::frames_processed);
    if (inline_runner) {
      inlined.fetch_add(1, std::memory_order_relaxed);
      counters->add(&ServerStats::frames_inline);
    }
    deliver(std::move(reply));
    std::lock_guard<std::mutex> lock(mu);
    if (spare.capacity() < t.job.payload.capacity()) spare.swap(t.job.payload);
    if (stop) {
      busy = false;
      return false;
    }
    if (!slots[0] && !slots[1]) {
      busy = false;
      return true;
    }
    take_locked(t);
  }
}

Reply Worker::process(const FrameJob& job, image::RgbImage& image, const std::shared_ptr<const GoalState>& g,
                      std::uint32_t id, const std::vector<std::string>& q,
                      const std::vector<perception::LabeledBox>& boxes) {
  const std::int64_t t0 = now_us();
  auto frame = proto::parse_frame_view(job.payload);
  if (!frame)
    return proto::ErrorMsg{frame.error().code, "frame " + std::to_string(job.sequence) + ": " + frame.error().message};
  if (auto s = jpeg->decode(frame->jpeg, image); !s) {
    counters->add(&ServerStats::jpeg_errors);
    return proto::ErrorMsg{s.error().code, "frame " + std::to_string(job.sequence) +
                                               ": corrupt JPEG: " + s.error().message.substr(0, 512)};
  }
  const std::int64_t t1 = now_us();
  proto::DetectionsMsg msg;
  msg.frame_sequence = job.sequence;
  msg.camera = frame->camera;
  if (!q.empty()) {
    auto dets = detector->detect(image, q);
    if (!dets) {
      counters->add(&ServerStats::detector_errors);
      return proto::ErrorMsg{dets.error().code, "frame " + std::to_string(job.sequence) + ": detector " +
                                                    std::string(detector->name()) + ": " + dets.error().message};
    }
    msg.detections = std::move(*dets);
    if (msg.detections.size() > proto::kMaxDetections) msg.detections.resize(proto::kMaxDetections);
  }
  if (frame->camera == CameraId::kShelf && g && !boxes.empty()) {
    msg.goal_similarity =
        perception::goal_similarity(boxes, std::span<const Detection>(msg.detections), similarity).score;
  }
  const std::int64_t t2 = now_us();
  msg.timings.receive_us = job.receive_us;
  msg.timings.decode_us = static_cast<std::uint64_t>(t1 - t0);
  msg.timings.inference_us = static_cast<std::uint64_t>(t2 - t1);
  // A reply cannot carry its own send time: this is the previous reply's (encode + write).
  msg.timings.send_us = last_send_us.load(std::memory_order_relaxed);
  if (observer) observer->on_frame(FrameRecord{robot, id, *frame, msg});
  return msg;
}

}  // namespace grasp::host_link::detail
