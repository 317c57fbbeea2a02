// SessionRecorder: the observer side (copy, queue, return) and the writer thread (one Recording
// per robot session).
#include "grasp/host_record/session_recorder.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <ctime>
#include <system_error>

#include "grasp/mcap/file.hpp"

namespace grasp::host_record {

struct SessionRecorder::Item {
  enum class Kind { kUp, kDown, kFrame, kTelemetry, kTask };
  Kind kind = Kind::kUp;
  std::string robot;
  std::uint64_t time_ns = 0;
  std::string reason;
  // kFrame
  CameraId camera = CameraId::kEffector;
  std::uint64_t capture_time_us = 0;
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> jpeg;
  proto::DetectionsMsg reply;
  // kTelemetry / kTask
  proto::TelemetryMsg telemetry;
  proto::TaskMsg task;
};

WallClockNs system_wall_clock() {
  return [] {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count());
  };
}

std::string SessionRecorder::file_name(const std::string& robot, std::uint64_t time_ns) {
  std::string name;
  for (char ch : robot) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '_' || ch == '-';
    name.push_back(ok ? ch : '_');
  }
  if (name.empty() || name[0] == '.') name.insert(name.begin(), 'r');
  const std::time_t secs = static_cast<std::time_t>(time_ns / 1'000'000'000ULL);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
  return name + "-" + stamp + ".mcap";
}

Result<std::shared_ptr<SessionRecorder>> SessionRecorder::create(RecorderConfig cfg, WallClockNs clock) {
  std::error_code ec;
  std::filesystem::create_directories(cfg.dir, ec);
  if (ec || !std::filesystem::is_directory(cfg.dir, ec)) {
    return make_error(ErrorCode::kIo, "record: cannot create the directory " + cfg.dir.string() + ": " + ec.message());
  }
  if (cfg.chunk_size < 1024) return make_error(ErrorCode::kInvalidArgument, "record: chunk_size must be >= 1024");
  std::shared_ptr<SessionRecorder> r(new SessionRecorder(std::move(cfg), std::move(clock)));
  r->thread_ = std::thread([p = r.get()] { p->run(); });
  return r;
}

SessionRecorder::SessionRecorder(RecorderConfig cfg, WallClockNs clock)
    : cfg_(std::move(cfg)), clock_(std::move(clock)) {}

SessionRecorder::~SessionRecorder() { stop(); }

void SessionRecorder::push(Item item, bool droppable) {
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_) return;
  if (droppable && queued_bytes_ + item.jpeg.size() > cfg_.max_queue_bytes) {
    ++stats_.dropped;
    return;
  }
  queued_bytes_ += item.jpeg.size();
  queue_.push_back(std::move(item));
  cv_.notify_one();
}

void SessionRecorder::on_frame(const host_link::FrameRecord& r) noexcept {
  Item it;
  it.kind = Item::Kind::kFrame;
  it.robot = r.robot;
  // The frame was received before it was decoded and detected: the host's receive time.
  const std::uint64_t spent_ns = (r.reply.timings.decode_us + r.reply.timings.inference_us) * 1000;
  const std::uint64_t now = clock_();
  it.time_ns = now > spent_ns ? now - spent_ns : now;
  it.camera = r.frame.camera;
  it.capture_time_us = r.frame.capture_time_us;
  it.width = r.frame.width;
  it.height = r.frame.height;
  it.jpeg.assign(r.frame.jpeg.begin(), r.frame.jpeg.end());
  it.reply = r.reply;
  push(std::move(it), true);
}

void SessionRecorder::on_telemetry(const std::string& robot, const proto::TelemetryMsg& t) noexcept {
  Item it;
  it.kind = Item::Kind::kTelemetry;
  it.robot = robot;
  it.time_ns = clock_();
  it.telemetry = t;
  push(std::move(it), true);
}

void SessionRecorder::on_session_up(const std::string& robot) noexcept {
  Item it;
  it.kind = Item::Kind::kUp;
  it.robot = robot;
  it.time_ns = clock_();
  push(std::move(it), false);
}

void SessionRecorder::on_session_down(const std::string& robot, const std::string& why) noexcept {
  Item it;
  it.kind = Item::Kind::kDown;
  it.robot = robot;
  it.time_ns = clock_();
  it.reason = why;
  push(std::move(it), false);
}

void SessionRecorder::on_task(const std::string& robot, const proto::TaskMsg& task) noexcept {
  Item it;
  it.kind = Item::Kind::kTask;
  it.robot = robot;
  it.time_ns = clock_();
  it.task = task;
  push(std::move(it), false);
}

void SessionRecorder::run() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) break;  // stopping, and everything is written
    Item item = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= item.jpeg.size();
    busy_ = true;
    lock.unlock();
    handle(item);
    lock.lock();
    busy_ = false;
    if (queue_.empty()) idle_cv_.notify_all();
  }
  lock.unlock();
  std::vector<std::string> robots;
  for (auto& [robot, o] : open_) robots.push_back(robot);
  for (auto& robot : robots) close_file(robot, clock_(), "recording stopped");
  lock.lock();
  idle_cv_.notify_all();
}

void SessionRecorder::handle(Item& it) {
  if (it.kind == Item::Kind::kUp) return open_file(it.robot, it.time_ns);
  if (it.kind == Item::Kind::kDown) return close_file(it.robot, it.time_ns, it.reason);
  auto o = open_.find(it.robot);
  if (o == open_.end()) {  // the session came up before the recorder was attached
    open_file(it.robot, it.time_ns);
    o = open_.find(it.robot);
  }
  if (o == open_.end() || o->second.failed) {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.lost;
    return;
  }
  Recording& rec = *o->second.rec;
  Status s;
  std::uint64_t RecorderStats::*counter = &RecorderStats::frames;
  switch (it.kind) {
    case Item::Kind::kFrame:
      s = rec.frame(it.time_ns, it.camera, it.capture_time_us, it.width, it.height, it.jpeg, it.reply);
      break;
    case Item::Kind::kTelemetry:
      s = rec.telemetry(it.time_ns, it.telemetry);
      counter = &RecorderStats::telemetry;
      break;
    case Item::Kind::kTask:
      s = rec.task(it.time_ns, it.task);
      counter = &RecorderStats::tasks;
      break;
    case Item::Kind::kUp:
    case Item::Kind::kDown:
      break;
  }
  if (!s) {
    o->second.failed = true;
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.lost;  // the record that failed
    }
    return on_write_error(it.robot, o->second.info, s);
  }
  std::lock_guard<std::mutex> lock(mu_);
  ++(stats_.*counter);
  infos_[o->second.info].counts = rec.counts();
  infos_[o->second.info].bytes = rec.bytes();
}

void SessionRecorder::open_file(const std::string& robot, std::uint64_t time_ns) {
  if (open_.count(robot) != 0) close_file(robot, time_ns, "a new session began");
  const std::string name = file_name(robot, time_ns);
  std::filesystem::path path = cfg_.dir / name;
  std::error_code ec;
  for (int n = 1; std::filesystem::exists(path, ec) && n < 1000; ++n) {  // a reconnect within the second
    path = cfg_.dir / (name.substr(0, name.size() - 5) + "-" + std::to_string(n) + ".mcap");
  }
  RecordingInfo info{robot, path.string(), {}, 0, true, {}};
  auto sink = cfg_.open_sink ? cfg_.open_sink(path.string()) : Result<std::unique_ptr<mcap::Sink>>(Error{});
  if (!cfg_.open_sink) {
    auto f = mcap::FileSink::create(path.string());
    sink = f ? Result<std::unique_ptr<mcap::Sink>>(std::move(*f)) : Result<std::unique_ptr<mcap::Sink>>(f.error());
  }
  auto rec = sink ? Recording::create(path.string(), std::move(*sink), cfg_.chunk_size)
                  : Result<std::unique_ptr<Recording>>(sink.error());
  Open o;
  if (rec) {
    o.rec = std::move(*rec);
    if (auto s = o.rec->session_event(time_ns, robot, true, ""); !s) rec = s.error();
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.files_opened;
    o.info = infos_.size();
    infos_.push_back(info);
  }
  o.failed = !rec;
  const std::size_t index = o.info;
  open_[robot] = std::move(o);
  if (!rec) return on_write_error(robot, index, rec.error());
  spdlog::info("record: robot '{}': recording to {}", robot, path.string());
}

void SessionRecorder::close_file(const std::string& robot, std::uint64_t time_ns, const std::string& why) {
  auto it = open_.find(robot);
  if (it == open_.end()) return;
  Open o = std::move(it->second);
  open_.erase(it);
  if (o.failed || !o.rec) return;
  Status s = o.rec->session_event(time_ns, robot, false, why);
  const Status c = o.rec->close();
  if (s) s = c;
  if (!s) return on_write_error(robot, o.info, s);
  const RecordingCounts counts = o.rec->counts();
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.files_closed;
    auto& info = infos_[o.info];
    info.open = false;
    info.counts = counts;
    info.bytes = o.rec->bytes();
  }
  spdlog::info("record: robot '{}': wrote {}: {} frames, {} telemetry, {} tasks, {} bytes", robot, o.rec->path(),
               counts.frames, counts.telemetry, counts.tasks, o.rec->bytes());
}

// The file stops; the robot's session does not.
void SessionRecorder::on_write_error(const std::string& robot, std::size_t info, const Status& s) {
  std::string path;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.write_errors;
    infos_[info].open = false;
    infos_[info].error = s.error().message;
    path = infos_[info].path;
  }
  spdlog::error("record: robot '{}': recording {} stopped ({}): {}", robot, path, to_string(s.error().code),
                s.error().message);
}

void SessionRecorder::drain() {
  std::unique_lock<std::mutex> lock(mu_);
  idle_cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
}

void SessionRecorder::stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
    cv_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

RecorderStats SessionRecorder::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

std::vector<RecordingInfo> SessionRecorder::recordings() const {
  std::lock_guard<std::mutex> lock(mu_);
  return infos_;
}

}  // namespace grasp::host_record
