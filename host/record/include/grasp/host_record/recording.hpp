#pragma once
// One robot session's MCAP file (the topics of grasp/mcap/foxglove.hpp): created with every
// schema and channel, then fed session events, answered frames (image + annotations +
// detections), telemetry and tasks, then closed (summary + footer). Single-threaded: the
// recorder's writer thread owns it. The first write error stops it (status()).
#include <cstdint>
#include <memory>
#include <string>

#include "grasp/mcap/writer.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::host_record {

struct RecordingCounts {
  std::uint64_t frames = 0;  // each: one image, one annotations and one detections message
  std::uint64_t telemetry = 0;
  std::uint64_t tasks = 0;
  std::uint64_t session_events = 0;
};

class Recording {
 public:
  // Writes to `sink` (normally an mcap::FileSink of `path`).
  static Result<std::unique_ptr<Recording>> create(std::string path, std::unique_ptr<mcap::Sink> sink,
                                                   std::size_t chunk_size);

  Status session_event(std::uint64_t time_ns, const std::string& robot, bool up, const std::string& reason);
  // time_ns: when the host received it; the frame's capture time becomes the publish time.
  Status frame(std::uint64_t time_ns, CameraId camera, std::uint64_t capture_time_us, int width, int height,
               std::span<const std::uint8_t> jpeg, const proto::DetectionsMsg& reply);
  Status telemetry(std::uint64_t time_ns, const proto::TelemetryMsg& t);
  Status task(std::uint64_t time_ns, const proto::TaskMsg& t);
  Status close();

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] const RecordingCounts& counts() const noexcept { return counts_; }
  [[nodiscard]] std::uint64_t bytes() const noexcept { return writer_->bytes_written(); }
  [[nodiscard]] const Status& status() const noexcept { return writer_->status(); }

 private:
  Recording(std::string path, std::unique_ptr<mcap::Writer> w) : path_(std::move(path)), writer_(std::move(w)) {}
  Status add_channels();

  std::string path_;
  std::unique_ptr<mcap::Writer> writer_;
  RecordingCounts counts_;
  std::uint16_t image_[2]{}, annotations_[2]{}, detections_[2]{};
  std::uint16_t telemetry_ = 0, task_ = 0, session_ = 0;
};

}  // namespace grasp::host_record
