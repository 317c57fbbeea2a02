#pragma once
// Reads a grasp-host recording back (grasp-host replay): each answered frame as its JPEG with the
// Detections that were sent for it, and the task the robot was on. An image and its detections
// are paired by camera and capture time; a truncated recording gives the frames of its complete
// chunks.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grasp/mcap/file.hpp"
#include "grasp/mcap/reader.hpp"
#include "grasp/proto/messages.hpp"

namespace grasp::host_record {

struct RecordedFrame {
  CameraId camera = CameraId::kEffector;
  std::uint64_t capture_time_us = 0;
  std::uint64_t log_time_ns = 0;  // when the host received it
  std::vector<std::uint8_t> jpeg;
  proto::DetectionsMsg recorded;
};

class RecordingReader {
 public:
  static Result<std::unique_ptr<RecordingReader>> open(const std::string& path);

  // The next answered frame; nullopt at the end.
  Result<std::optional<RecordedFrame>> next();
  // The last task recorded before the frame next() returned (nullopt: none yet).
  [[nodiscard]] const std::optional<proto::TaskMsg>& task() const noexcept { return task_; }
  [[nodiscard]] bool truncated() const noexcept { return reader_.truncated(); }
  [[nodiscard]] std::uint64_t telemetry_messages() const noexcept { return telemetry_; }

 private:
  explicit RecordingReader(std::unique_ptr<mcap::FileSource> src) : src_(std::move(src)), reader_(*src_) {}
  std::unique_ptr<mcap::FileSource> src_;
  mcap::StreamReader reader_;
  std::optional<proto::TaskMsg> task_;
  std::array<std::optional<RecordedFrame>, 2> pending_;  // an image waiting for its detections, per camera
  std::uint64_t telemetry_ = 0;
};

}  // namespace grasp::host_record
