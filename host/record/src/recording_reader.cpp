#include "grasp/host_record/recording_reader.hpp"

#include "grasp/mcap/foxglove.hpp"

namespace grasp::host_record {

Result<std::unique_ptr<RecordingReader>> RecordingReader::open(const std::string& path) {
  auto src = mcap::FileSource::open(path);
  if (!src) return src.error();
  return std::unique_ptr<RecordingReader>(new RecordingReader(std::move(*src)));
}

Result<std::optional<RecordedFrame>> RecordingReader::next() {
  for (;;) {
    auto m = reader_.next();
    if (!m) return m.error();
    if (!*m) return std::optional<RecordedFrame>();
    const mcap::Message& msg = **m;
    const auto ch = reader_.channels().find(msg.channel_id);
    if (ch == reader_.channels().end()) continue;
    const std::string& topic = ch->second.topic;
    for (CameraId cam : {CameraId::kEffector, CameraId::kShelf}) {
      const std::size_t c = cam == CameraId::kShelf ? 1 : 0;
      if (topic == mcap::image_topic(cam)) {
        auto img = mcap::parse_compressed_image(msg.data);
        if (!img) return make_error(img.error().code, topic + ": " + img.error().message);
        RecordedFrame f;
        f.camera = cam;
        f.capture_time_us = msg.publish_time_ns / 1000;
        f.log_time_ns = msg.log_time_ns;
        f.jpeg = std::move(img->data);
        pending_[c] = std::move(f);
      } else if (topic == mcap::detections_topic(cam)) {
        auto det = proto::parse_detections(msg.data);
        if (!det) return make_error(det.error().code, topic + ": " + det.error().message);
        if (!pending_[c] || pending_[c]->capture_time_us != msg.publish_time_ns / 1000) continue;
        RecordedFrame f = std::move(*pending_[c]);
        pending_[c].reset();
        f.recorded = std::move(*det);
        return std::optional<RecordedFrame>(std::move(f));
      }
    }
    if (topic == mcap::kTaskTopic) {
      auto t = proto::parse_task(msg.data);
      if (!t) return make_error(t.error().code, topic + ": " + t.error().message);
      task_ = std::move(*t);
    } else if (topic == mcap::kTelemetryTopic) {
      ++telemetry_;
    }
  }
}

}  // namespace grasp::host_record
