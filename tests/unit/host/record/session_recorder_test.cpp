// SessionRecorder: one MCAP file per robot session with every topic, times from the injected
// clock, files finalised at session end and at stop(), a full queue drops (counted), and a
// failing sink stops the file, never the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>

#include "grasp/host_record/recording_reader.hpp"
#include "grasp/host_record/session_recorder.hpp"
#include "grasp/mcap/file.hpp"
#include "grasp/mcap/foxglove.hpp"
#include "grasp/mcap/reader.hpp"

namespace grasp::host_record {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kT0 = 1'766'367'000'000'000'000ULL;  // 2025-12-22T01:30:00Z

struct Fixture {
  fs::path dir;
  std::atomic<std::uint64_t> now{kT0};
  explicit Fixture(const std::string& name) : dir(fs::path(::testing::TempDir()) / ("record_" + name)) {
    fs::remove_all(dir);
  }
  ~Fixture() { fs::remove_all(dir); }
  WallClockNs clock() {
    return [this] { return now.load(); };
  }
};

const std::vector<std::uint8_t> kJpeg(600, 0xAB);

void send_frame(SessionRecorder& r, const std::string& robot, CameraId cam, std::uint64_t capture_us,
                std::uint32_t seq) {
  proto::FrameView f;
  f.camera = cam;
  f.capture_time_us = capture_us;
  f.width = 320;
  f.height = 240;
  f.jpeg = kJpeg;
  proto::DetectionsMsg reply;
  reply.frame_sequence = seq;
  reply.camera = cam;
  reply.detections = {{"blue cup", Box{0.5, 0.5, 0.1, 0.1}, 0.9}};
  reply.timings.decode_us = 300;
  reply.timings.inference_us = 700;
  r.on_frame(host_link::FrameRecord{robot, 1, f, reply});
}

struct FileContents {
  std::map<std::string, int> counts;
  std::vector<mcap::Message> messages;
  std::map<std::uint16_t, std::string> topics;
  bool truncated = true;
};

FileContents read_file(const std::string& path) {
  FileContents out;
  auto src = mcap::FileSource::open(path);
  EXPECT_TRUE(src);
  if (!src) return out;
  mcap::StreamReader r(**src);
  for (;;) {
    auto m = r.next();
    EXPECT_TRUE(m) << m.error().describe();
    if (!m || !*m) break;
    ++out.counts[r.channels().at((*m)->channel_id).topic];
    out.messages.push_back(std::move(**m));
  }
  for (const auto& [id, c] : r.channels()) out.topics[id] = c.topic;
  out.truncated = r.truncated();
  return out;
}

TEST(SessionRecorder, RecordsASessionToOneFileWithEveryTopic) {
  Fixture fx("one");
  auto rec = SessionRecorder::create({fx.dir}, fx.clock());
  ASSERT_TRUE(rec) << rec.error().describe();
  auto& r = **rec;
  r.on_session_up("arm-1");
  proto::TaskMsg task;
  task.task_id = 1;
  r.on_task("arm-1", task);
  fx.now += 5'000'000;
  send_frame(r, "arm-1", CameraId::kEffector, 1'000, 1);
  send_frame(r, "arm-1", CameraId::kShelf, 2'000, 2);
  send_frame(r, "arm-1", CameraId::kEffector, 3'000, 3);
  proto::TelemetryMsg t;
  t.fsm_state = "SEARCH";
  r.on_telemetry("arm-1", t);
  r.on_session_down("arm-1", "peer closed");
  r.drain();
  const auto infos = r.recordings();
  ASSERT_EQ(infos.size(), 1u);
  EXPECT_FALSE(infos[0].open);
  EXPECT_EQ(fs::path(infos[0].path).filename(), "arm-1-20251222T013000Z.mcap");
  EXPECT_EQ(infos[0].counts.frames, 3u);
  const auto f = read_file(infos[0].path);
  EXPECT_FALSE(f.truncated);
  EXPECT_EQ(f.counts.at("/effector/image"), 2);
  EXPECT_EQ(f.counts.at("/effector/annotations"), 2);
  EXPECT_EQ(f.counts.at("/effector/detections"), 2);
  EXPECT_EQ(f.counts.at("/shelf/image"), 1);
  EXPECT_EQ(f.counts.at("/telemetry"), 1);
  EXPECT_EQ(f.counts.at("/task"), 1);
  EXPECT_EQ(f.counts.at("/session"), 2);
  EXPECT_EQ(f.topics.size(), 9u);
  // The first image: published at its capture time, logged when received (before decode + inference).
  for (const auto& m : f.messages) {
    if (f.topics.at(m.channel_id) != "/effector/image") continue;
    EXPECT_EQ(m.publish_time_ns, 1'000'000u);
    EXPECT_EQ(m.log_time_ns, kT0 + 5'000'000 - 1'000'000);
    auto img = mcap::parse_compressed_image(m.data);
    ASSERT_TRUE(img);
    EXPECT_EQ(img->data, kJpeg);
    EXPECT_EQ(img->format, "jpeg");
    break;
  }
  const auto s = r.stats();
  EXPECT_EQ(s.frames, 3u);
  EXPECT_EQ(s.telemetry, 1u);
  EXPECT_EQ(s.tasks, 1u);
  EXPECT_EQ(s.files_closed, 1u);
  EXPECT_EQ(s.dropped, 0u);
}

TEST(RecordingReader, GivesEachFrameWithItsRecordedDetectionsAndTheTask) {
  Fixture fx("reader");
  auto rec = SessionRecorder::create({fx.dir}, fx.clock());
  ASSERT_TRUE(rec);
  (*rec)->on_session_up("arm");
  proto::TaskMsg task;
  task.task_id = 7;
  task.goal.instruction = "Put the blue cup on the top shelf";
  task.goal.workspace = default_workspace();
  (*rec)->on_task("arm", task);
  send_frame(**rec, "arm", CameraId::kEffector, 1'000, 11);
  send_frame(**rec, "arm", CameraId::kShelf, 2'000, 12);
  (*rec)->stop();
  auto reader = RecordingReader::open((*rec)->recordings().at(0).path);
  ASSERT_TRUE(reader) << reader.error().describe();
  std::vector<RecordedFrame> frames;
  for (;;) {
    auto f = (*reader)->next();
    ASSERT_TRUE(f) << f.error().describe();
    if (!*f) break;
    frames.push_back(std::move(**f));
  }
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].camera, CameraId::kEffector);
  EXPECT_EQ(frames[0].capture_time_us, 1'000u);
  EXPECT_EQ(frames[0].jpeg, kJpeg);
  EXPECT_EQ(frames[0].recorded.frame_sequence, 11u);
  ASSERT_EQ(frames[0].recorded.detections.size(), 1u);
  EXPECT_EQ(frames[0].recorded.detections[0].label, "blue cup");
  EXPECT_EQ(frames[1].camera, CameraId::kShelf);
  ASSERT_TRUE((*reader)->task().has_value());
  EXPECT_EQ((*reader)->task()->task_id, 7u);
  EXPECT_EQ((*reader)->task()->goal, task.goal);
  EXPECT_FALSE((*reader)->truncated());
}

TEST(SessionRecorder, EverySessionGetsItsOwnFileEvenWithinOneSecond) {
  Fixture fx("two");
  auto rec = SessionRecorder::create({fx.dir}, fx.clock());
  ASSERT_TRUE(rec);
  for (int i = 0; i < 2; ++i) {
    (*rec)->on_session_up("arm");
    send_frame(**rec, "arm", CameraId::kEffector, 1, 1);
    (*rec)->on_session_down("arm", "peer closed");
  }
  (*rec)->drain();
  const auto infos = (*rec)->recordings();
  ASSERT_EQ(infos.size(), 2u);
  EXPECT_NE(infos[0].path, infos[1].path);
  EXPECT_EQ(fs::path(infos[1].path).filename(), "arm-20251222T013000Z-1.mcap");
  for (const auto& i : infos) EXPECT_EQ(read_file(i.path).counts.at("/effector/image"), 1);
}

TEST(SessionRecorder, StopFinalisesTheOpenFiles) {
  Fixture fx("stop");
  auto rec = SessionRecorder::create({fx.dir}, fx.clock());
  ASSERT_TRUE(rec);
  (*rec)->on_session_up("a");
  (*rec)->on_session_up("b/../x");
  send_frame(**rec, "a", CameraId::kEffector, 1, 1);
  (*rec)->stop();
  const auto infos = (*rec)->recordings();
  ASSERT_EQ(infos.size(), 2u);
  EXPECT_EQ(fs::path(infos[1].path).filename(), "b_.._x-20251222T013000Z.mcap");
  for (const auto& i : infos) {
    EXPECT_FALSE(i.open);
    const auto f = read_file(i.path);
    EXPECT_FALSE(f.truncated) << i.path;
    EXPECT_EQ(f.counts.at("/session"), 2);
  }
  EXPECT_EQ((*rec)->stats().files_closed, 2u);
}

TEST(SessionRecorder, AFullQueueDropsFramesButKeepsSessionEvents) {
  Fixture fx("full");
  RecorderConfig cfg{fx.dir};
  cfg.max_queue_bytes = 0;  // no room for any JPEG
  auto rec = SessionRecorder::create(cfg, fx.clock());
  ASSERT_TRUE(rec);
  (*rec)->on_session_up("a");
  for (std::uint32_t i = 0; i < 10; ++i) send_frame(**rec, "a", CameraId::kEffector, i, i);
  (*rec)->on_session_down("a", "done");
  (*rec)->drain();
  EXPECT_EQ((*rec)->stats().dropped, 10u);
  EXPECT_EQ((*rec)->stats().frames, 0u);
  EXPECT_EQ(read_file((*rec)->recordings().at(0).path).counts.at("/session"), 2);
}

// Accepts `limit` bytes, then fails like a full disk.
class FailingSink : public mcap::Sink {
 public:
  explicit FailingSink(std::size_t limit) : limit_(limit) {}
  Status write(std::span<const std::uint8_t> b) override {
    if (written_ + b.size() > limit_) return make_error(ErrorCode::kIo, "No space left on device");
    written_ += b.size();
    return {};
  }

 private:
  std::size_t limit_;
  std::size_t written_ = 0;
};

TEST(SessionRecorder, AWriteErrorStopsThatFileWithANamedErrorAndCountsWhatIsLost) {
  Fixture fx("fail");
  RecorderConfig cfg{fx.dir};
  cfg.chunk_size = 1024;
  cfg.open_sink = [](const std::string&) -> Result<std::unique_ptr<mcap::Sink>> {
    return std::unique_ptr<mcap::Sink>(std::make_unique<FailingSink>(20'000));
  };
  auto rec = SessionRecorder::create(cfg, fx.clock());
  ASSERT_TRUE(rec);
  (*rec)->on_session_up("a");
  for (std::uint32_t i = 0; i < 40; ++i) send_frame(**rec, "a", CameraId::kEffector, i, i);
  (*rec)->on_session_down("a", "done");
  (*rec)->drain();
  const auto s = (*rec)->stats();
  EXPECT_EQ(s.write_errors, 1u);
  EXPECT_GT(s.frames, 0u);
  EXPECT_GT(s.lost, 0u);
  EXPECT_EQ(s.frames + s.lost, 40u);
  EXPECT_EQ(s.files_closed, 0u);
  const auto info = (*rec)->recordings().at(0);
  EXPECT_NE(info.error.find("mcap: write failed at byte"), std::string::npos) << info.error;
  EXPECT_NE(info.error.find("No space left on device"), std::string::npos) << info.error;
}

TEST(SessionRecorder, RefusesADirectoryItCannotCreate) {
  auto rec = SessionRecorder::create({"/proc/no-such-dir/rec"});
  ASSERT_FALSE(rec);
  EXPECT_NE(rec.error().message.find("/proc/no-such-dir/rec"), std::string::npos);
}

}  // namespace
}  // namespace grasp::host_record
