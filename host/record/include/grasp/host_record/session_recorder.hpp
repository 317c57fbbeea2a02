#pragma once
// grasp-host serve --record DIR: every robot session to its own MCAP file,
// DIR/<robot>-<UTC start, 20261222T013000Z>.mcap, finalised (summary, footer) when the session
// ends and at stop().
//
// A ServerObserver that never blocks the server: each call copies what it needs (the JPEG too)
// into a bounded queue and returns; one writer thread encodes and writes. When the queue is full
// (max_queue_bytes) frames and telemetry are dropped and counted; session and task events are
// always queued (they are few and mark the file boundaries). A write error (full disk, ...) stops
// that session's file with a logged error naming it; the robot's session goes on, and what it
// sends until its next session is counted as lost.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "grasp/host_link/server.hpp"
#include "grasp/host_record/recording.hpp"
#include "grasp/mcap/sink.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::host_record {

struct RecorderConfig {
  std::filesystem::path dir;                            // created if missing
  std::size_t max_queue_bytes = std::size_t{64} << 20;  // JPEG bytes waiting for the writer
  std::size_t chunk_size = std::size_t{1} << 20;
  // Opens a file's sink; empty: mcap::FileSink::create (tests inject failing sinks).
  std::function<Result<std::unique_ptr<mcap::Sink>>(const std::string& path)> open_sink;
};

struct RecorderStats {
  std::uint64_t frames = 0;  // written
  std::uint64_t telemetry = 0;
  std::uint64_t tasks = 0;
  std::uint64_t dropped = 0;  // the queue was full
  std::uint64_t lost = 0;     // after a write error stopped their file
  std::uint64_t files_opened = 0;
  std::uint64_t files_closed = 0;  // finalised without error
  std::uint64_t write_errors = 0;
};

struct RecordingInfo {
  std::string robot;
  std::string path;
  RecordingCounts counts;
  std::uint64_t bytes = 0;
  bool open = false;
  std::string error;  // empty: no error
};

// Nanoseconds since the Unix epoch (injected for tests).
using WallClockNs = std::function<std::uint64_t()>;
WallClockNs system_wall_clock();

class SessionRecorder final : public host_link::ServerObserver {
 public:
  static Result<std::shared_ptr<SessionRecorder>> create(RecorderConfig cfg, WallClockNs clock = system_wall_clock());
  ~SessionRecorder() override;
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  void on_frame(const host_link::FrameRecord& r) noexcept override;
  void on_telemetry(const std::string& robot, const proto::TelemetryMsg& t) noexcept override;
  void on_session_up(const std::string& robot) noexcept override;
  void on_session_down(const std::string& robot, const std::string& why) noexcept override;
  void on_task(const std::string& robot, const proto::TaskMsg& task) noexcept override;

  // Writes what is queued, finalises every open file and joins the writer. Idempotent.
  void stop();
  // Waits until the writer has taken everything queued so far (tests).
  void drain();
  [[nodiscard]] RecorderStats stats() const;
  [[nodiscard]] std::vector<RecordingInfo> recordings() const;

  // "<robot>-<20261222T013000Z>.mcap", the robot name reduced to [A-Za-z0-9._-].
  static std::string file_name(const std::string& robot, std::uint64_t time_ns);

 private:
  struct Item;
  SessionRecorder(RecorderConfig cfg, WallClockNs clock);
  void push(Item item, bool droppable);
  void run();
  void handle(Item& item);
  void open_file(const std::string& robot, std::uint64_t time_ns);
  void close_file(const std::string& robot, std::uint64_t time_ns, const std::string& why);
  void on_write_error(const std::string& robot, std::size_t info, const Status& s);

  RecorderConfig cfg_;
  WallClockNs clock_;
  mutable std::mutex mu_;  // guards the queue, stats_, infos_
  std::condition_variable cv_;
  std::condition_variable idle_cv_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool busy_ = false;
  bool stopping_ = false;
  RecorderStats stats_;
  std::vector<RecordingInfo> infos_;
  // Writer thread only.
  struct Open {
    std::unique_ptr<Recording> rec;
    std::size_t info = 0;  // index in infos_
    bool failed = false;
  };
  std::map<std::string, Open> open_;
  std::thread thread_;
};

}  // namespace grasp::host_record
