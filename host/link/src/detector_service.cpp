// The detector service: a pool of inference threads shared by every robot session (see
// detector_service.hpp for the scheduling rules).
#include "detector_service.hpp"

#include <algorithm>
#include <span>
#include <unordered_set>

namespace grasp::host_link::detail {

struct DetectorService::Worker {
  std::unique_ptr<perception::Detector> detector;
  std::optional<image::JpegDecoder> jpeg;
  std::vector<image::RgbImage> images;  // decode targets, one per batch entry, reused
  std::thread thread;
};

// One frame a worker took, with the session state it is answered against.
struct DetectorService::Taken {
  std::shared_ptr<RobotSlots> slots;
  FrameJob job;
  std::shared_ptr<const GoalState> goal;
  std::uint32_t task_id = 0;
  std::vector<std::string> queries;
  std::vector<perception::LabeledBox> boxes;
  std::optional<proto::FrameView> frame;
  std::int64_t t0_us = 0, decoded_us = 0;
  std::optional<Reply> reply;  // set early on a parse/decode/detector error
  std::vector<Detection> detections;
};

namespace {

std::size_t camera_of(const FrameJob& job) { return !job.payload.empty() && job.payload[0] == 1 ? 1 : 0; }

std::uint32_t shape_of(const FrameJob& job) {
  auto f = proto::parse_frame_view(job.payload);
  if (!f || f->width == 0 || f->height == 0) return 0;
  return static_cast<std::uint32_t>(f->width) << 16 | f->height;
}

proto::ErrorMsg frame_error(const FrameJob& job, ErrorCode code, const std::string& what) {
  return proto::ErrorMsg{code, "frame " + std::to_string(job.sequence) + ": " + what};
}

}  // namespace

DetectorService::DetectorService(Options options, std::shared_ptr<Counters> counters)
    : opt_(std::move(options)), counters_(std::move(counters)) {}

Result<std::unique_ptr<DetectorService>> DetectorService::create(const Options& options, const DetectorFactory& factory,
                                                                 std::shared_ptr<Counters> counters) {
  std::unique_ptr<DetectorService> s(new DetectorService(options, std::move(counters)));
  for (std::size_t i = 0; i < options.workers; ++i) {
    auto det = factory();
    if (!det) return make_error(det.error().code, "detector: " + det.error().message);
    if (!*det) return make_error(ErrorCode::kInternal, "detector: the factory returned no detector");
    auto jpeg = image::JpegDecoder::create(options.jpeg_limits);
    if (!jpeg) return jpeg.error();
    auto w = std::make_unique<Worker>();
    w->detector = std::move(*det);
    w->jpeg.emplace(std::move(*jpeg));
    s->workers_.push_back(std::move(w));
  }
  return s;
}

DetectorService::~DetectorService() { stop(); }

// Returns once every worker waits for frames, so the first frame finds them ready.
void DetectorService::start(std::shared_ptr<ServerObserver> observer) {
  std::unique_lock<std::mutex> lock(mu_);
  if (started_ || stop_) return;
  started_ = true;
  observer_ = std::move(observer);
  for (auto& w : workers_) {
    counters_->add(&ServerStats::detector_workers);
    w->thread = std::thread([this, wp = w.get()] { run(*wp); });
  }
  ready_cv_.wait(lock, [&] { return idle_ == workers_.size(); });
}

void DetectorService::stop() noexcept {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
    for (auto& r : ready_) r->queued = false;
    ready_.clear();
  }
  cv_.notify_all();
  for (auto& w : workers_) {
    if (!w->thread.joinable()) continue;
    w->thread.join();
    counters_->sub(&ServerStats::detector_workers);
  }
}

std::string_view DetectorService::detector_name() const noexcept {
  return workers_.empty() ? std::string_view("none") : workers_.front()->detector->name();
}

std::size_t DetectorService::max_batch() const noexcept {
  return workers_.empty() ? 1 : std::max<std::size_t>(1, workers_.front()->detector->max_batch());
}

std::shared_ptr<RobotSlots> DetectorService::open(std::string robot, RobotSlots::Deliver deliver) {
  return std::make_shared<RobotSlots>(std::move(robot), std::move(deliver));
}

void DetectorService::set_goal(RobotSlots& r, const GoalState& g, std::uint32_t task_id) {
  auto shared = std::make_shared<const GoalState>(g);
  std::vector<std::string> q;
  std::unordered_set<std::string> seen;
  for (const auto& grp : g.groups) {
    if (!grp.query.empty() && seen.insert(grp.query).second) q.push_back(grp.query);
  }
  auto boxes = perception::goal_boxes(g);
  std::lock_guard<std::mutex> lock(mu_);
  r.goal = std::move(shared);
  r.task_id = task_id;
  r.queries = std::move(q);
  r.goal_boxes = std::move(boxes);
}

bool DetectorService::push(const std::shared_ptr<RobotSlots>& r, FrameJob job) {
  job.shape = shape_of(job);
  const std::size_t cam = camera_of(job);
  bool dropped = false;
  bool wake = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (r->closed || stop_) return false;
    auto& slot = r->slots[cam];
    if (slot) {
      dropped = true;
      r->spare.swap(slot->payload);
    }
    slot = std::move(job);
    if (!r->in_flight && !r->queued) {
      r->queued = true;
      ready_.push_back(r);
      wake = true;
      if (idle_ > 0) counters_->add(&ServerStats::frames_handed_off);
    }
  }
  if (dropped) {
    r->dropped.fetch_add(1, std::memory_order_relaxed);
    counters_->add(&ServerStats::frames_dropped);
  }
  if (wake) cv_.notify_one();
  return dropped;
}

void DetectorService::close(RobotSlots& r) {
  {
    std::lock_guard<std::mutex> observe(r.observer_mu);
    r.observed_closed = true;
  }
  std::lock_guard<std::mutex> lock(mu_);
  r.closed = true;
  r.slots[0].reset();
  r.slots[1].reset();
  if (r.queued) {
    r.queued = false;
    std::erase_if(ready_, [&](const std::shared_ptr<RobotSlots>& p) { return p.get() == &r; });
  }
}

void DetectorService::run(Worker& w) {
  const std::size_t batch_max = std::max<std::size_t>(1, w.detector->max_batch());
  std::vector<Taken> batch;
  for (;;) {
    batch.clear();
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (++idle_ == workers_.size()) ready_cv_.notify_all();
      cv_.wait(lock, [&] { return stop_ || !ready_.empty(); });
      --idle_;
      if (stop_) return;
      take_batch_locked(batch_max, batch);
    }
    serve(w, batch);
    release(batch);
  }
}

// mu_ held, ready_ not empty. The first session in the queue, then (batching) the next queued
// sessions whose waiting frame has the first one's size.
void DetectorService::take_batch_locked(std::size_t max_batch, std::vector<Taken>& batch) {
  auto first = std::move(ready_.front());
  ready_.pop_front();
  take_locked(first, batch);
  const std::uint32_t shape = batch.front().job.shape;
  if (max_batch < 2 || shape == 0) return;
  for (auto it = ready_.begin(); it != ready_.end() && batch.size() < max_batch;) {
    RobotSlots& r = **it;
    const std::size_t other = 1 - r.last_served;
    const auto& next = r.slots[other] ? r.slots[other] : r.slots[r.last_served];
    if (next && next->shape == shape) {
      auto taken = std::move(*it);
      it = ready_.erase(it);
      take_locked(taken, batch);
    } else {
      ++it;
    }
  }
}

// mu_ held, `r` was queued (so it has a waiting frame). Cameras alternate when both wait.
void DetectorService::take_locked(const std::shared_ptr<RobotSlots>& r, std::vector<Taken>& batch) {
  r->queued = false;
  r->in_flight = true;
  const std::size_t other = 1 - r->last_served;
  const std::size_t pick = r->slots[other].has_value() ? other : r->last_served;
  r->last_served = pick;
  Taken& t = batch.emplace_back();
  t.slots = r;
  t.job = std::move(*r->slots[pick]);
  r->slots[pick].reset();
  t.goal = r->goal;
  t.task_id = r->task_id;
  t.queries = r->queries;
  t.boxes = r->goal_boxes;
}

// After the replies left: each session may queue again (at the back: round robin).
void DetectorService::release(std::vector<Taken>& batch) {
  bool requeued = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& t : batch) {
      RobotSlots& r = *t.slots;
      r.in_flight = false;
      if (r.spare.capacity() < t.job.payload.capacity()) r.spare.swap(t.job.payload);
      if (!r.closed && !stop_ && (r.slots[0] || r.slots[1])) {
        r.queued = true;
        ready_.push_back(t.slots);
        requeued = true;
      }
    }
  }
  if (requeued) cv_.notify_one();
}

// Decode every frame, detect each group of one decoded size in one call, answer each.
void DetectorService::serve(Worker& w, std::vector<Taken>& batch) {
  if (w.images.size() < batch.size()) w.images.resize(batch.size());
  std::vector<std::pair<std::uint64_t, std::vector<std::size_t>>> groups;  // (w << 32 | h, entries)
  for (std::size_t i = 0; i < batch.size(); ++i) {
    Taken& t = batch[i];
    t.t0_us = now_us();
    auto frame = proto::parse_frame_view(t.job.payload);
    if (!frame) {
      t.reply = frame_error(t.job, frame.error().code, frame.error().message);
      continue;
    }
    t.frame = *frame;
    if (auto s = w.jpeg->decode(frame->jpeg, w.images[i]); !s) {
      counters_->add(&ServerStats::jpeg_errors);
      t.reply = frame_error(t.job, s.error().code, "corrupt JPEG: " + s.error().message.substr(0, 512));
      continue;
    }
    t.decoded_us = now_us();
    if (t.queries.empty()) continue;
    const std::uint64_t key = static_cast<std::uint64_t>(w.images[i].width) << 32 | w.images[i].height;
    auto g = std::find_if(groups.begin(), groups.end(), [&](const auto& e) { return e.first == key; });
    if (g == groups.end()) g = groups.insert(groups.end(), {key, {}});
    g->second.push_back(i);
  }
  for (const auto& g : groups) detect_group(w, batch, g.second);
  for (auto& t : batch) finish(t);
}

void DetectorService::detect_group(Worker& w, std::vector<Taken>& batch, const std::vector<std::size_t>& group) {
  std::vector<const image::RgbImage*> images;
  std::vector<std::span<const std::string>> queries;
  for (std::size_t i : group) {
    images.push_back(&w.images[i]);
    queries.emplace_back(batch[i].queries);
  }
  auto results = w.detector->detect_batch(images, queries);
  counters_->add(&ServerStats::detector_batches);
  counters_->add(&ServerStats::detector_batch_frames, group.size());
  for (std::size_t k = 0; k < group.size(); ++k) {
    Taken& e = batch[group[k]];
    if (k >= results.size() || !results[k]) {
      counters_->add(&ServerStats::detector_errors);
      const std::string why = k < results.size() ? results[k].error().message : "no result";
      const ErrorCode code = k < results.size() ? results[k].error().code : ErrorCode::kInternal;
      e.reply = frame_error(e.job, code, "detector " + std::string(w.detector->name()) + ": " + why);
      continue;
    }
    e.detections = std::move(*results[k]);
    if (e.detections.size() > proto::kMaxDetections) e.detections.resize(proto::kMaxDetections);
  }
}

// Builds the Detections (S for shelf frames, timings), shows it to the observer, sends it.
void DetectorService::finish(Taken& t) {
  RobotSlots& r = *t.slots;
  if (!t.reply) {
    proto::DetectionsMsg msg;
    msg.frame_sequence = t.job.sequence;
    msg.camera = t.frame->camera;
    msg.detections = std::move(t.detections);
    if (t.frame->camera == CameraId::kShelf && t.goal && !t.boxes.empty()) {
      msg.goal_similarity =
          perception::goal_similarity(t.boxes, std::span<const Detection>(msg.detections), opt_.similarity).score;
    }
    msg.timings.receive_us = t.job.receive_us;
    msg.timings.decode_us = static_cast<std::uint64_t>(t.decoded_us - t.t0_us);
    // From this frame's decode to now: a batched frame waits for the whole batch.
    msg.timings.inference_us = static_cast<std::uint64_t>(now_us() - t.decoded_us);
    // A reply cannot carry its own send time: this is the previous reply's (encode + write).
    msg.timings.send_us = r.last_send_us.load(std::memory_order_relaxed);
    {
      // A frame of a session that has closed (its reply would go nowhere) never reaches the
      // observer, so its session-down is the last it hears of that session (a recorder would
      // otherwise open a new file for the late frame).
      std::lock_guard<std::mutex> lock(r.observer_mu);
      if (r.observed_closed)
        counters_->add(&ServerStats::frames_late);
      else if (observer_)
        observer_->on_frame(FrameRecord{r.robot, t.task_id, *t.frame, msg});
    }
    t.reply = std::move(msg);
  }
  // Counted before the reply leaves: whoever sees the reply sees the count.
  r.processed.fetch_add(1, std::memory_order_relaxed);
  counters_->add(&ServerStats::frames_processed);
  r.deliver(std::move(*t.reply), r.last_send_us);
}

}  // namespace grasp::host_link::detail
