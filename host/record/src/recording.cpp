// Recording: the GRASP topics on one mcap::Writer. Detections, telemetry and tasks are stored as
// their wire JSON, so replay parses them with the protocol's own parsers.
#include "grasp/host_record/recording.hpp"

#include <nlohmann/json.hpp>

#include "grasp/mcap/foxglove.hpp"

namespace grasp::host_record {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::size_t cam(CameraId c) { return c == CameraId::kShelf ? 1 : 0; }

}  // namespace

Result<std::unique_ptr<Recording>> Recording::create(std::string path, std::unique_ptr<mcap::Sink> sink,
                                                     std::size_t chunk_size) {
  mcap::WriterOptions opt;
  opt.profile = "";
  opt.library = "grasp-host";
  opt.chunk_size = chunk_size;
  auto w = mcap::Writer::open(std::move(sink), opt);
  if (!w) return w.error();
  std::unique_ptr<Recording> r(new Recording(std::move(path), std::move(*w)));
  if (auto s = r->add_channels(); !s) return s.error();
  return r;
}

Status Recording::add_channels() {
  auto& w = *writer_;
  auto schema = [&](const mcap::SchemaDef& d) {
    return w.add_schema(std::string(d.name), "jsonschema", bytes_of(d.json_schema));
  };
  auto image = schema(mcap::kCompressedImageSchema);
  auto ann = image ? schema(mcap::kImageAnnotationsSchema) : image;
  auto det = ann ? schema(mcap::kDetectionsSchema) : ann;
  auto tel = det ? schema(mcap::kTelemetrySchema) : det;
  auto task = tel ? schema(mcap::kTaskSchema) : tel;
  auto ses = task ? schema(mcap::kSessionSchema) : task;
  if (!ses) return ses.error();
  auto channel = [&](std::uint16_t sid, const std::string& topic, std::uint16_t& out) -> Status {
    auto c = w.add_channel(sid, topic, "json");
    if (!c) return c.error();
    out = *c;
    return {};
  };
  for (CameraId c : {CameraId::kEffector, CameraId::kShelf}) {
    if (auto s = channel(*image, mcap::image_topic(c), image_[cam(c)]); !s) return s;
    if (auto s = channel(*ann, mcap::annotations_topic(c), annotations_[cam(c)]); !s) return s;
    if (auto s = channel(*det, mcap::detections_topic(c), detections_[cam(c)]); !s) return s;
  }
  if (auto s = channel(*tel, std::string(mcap::kTelemetryTopic), telemetry_); !s) return s;
  if (auto s = channel(*task, std::string(mcap::kTaskTopic), task_); !s) return s;
  return channel(*ses, std::string(mcap::kSessionTopic), session_);
}

Status Recording::session_event(std::uint64_t time_ns, const std::string& robot, bool up, const std::string& reason) {
  const std::string j = nlohmann::json{{"event", up ? "up" : "down"}, {"robot", robot}, {"reason", reason}}.dump(
      -1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (auto s = writer_->write(session_, time_ns, time_ns, bytes_of(j)); !s) return s;
  ++counts_.session_events;
  return {};
}

Status Recording::frame(std::uint64_t time_ns, CameraId camera, std::uint64_t capture_time_us, int width, int height,
                        std::span<const std::uint8_t> jpeg, const proto::DetectionsMsg& reply) {
  const std::uint64_t capture_ns = capture_time_us * 1000;
  const auto c = cam(camera);
  const std::string img = mcap::compressed_image_json(capture_ns, to_string(camera), jpeg);
  if (auto s = writer_->write(image_[c], time_ns, capture_ns, bytes_of(img)); !s) return s;
  const std::string ann = mcap::image_annotations_json(capture_ns, reply.detections, width, height);
  if (auto s = writer_->write(annotations_[c], time_ns, capture_ns, bytes_of(ann)); !s) return s;
  const auto det = proto::encode_detections(reply);
  if (auto s = writer_->write(detections_[c], time_ns, capture_ns, det); !s) return s;
  ++counts_.frames;
  return {};
}

Status Recording::telemetry(std::uint64_t time_ns, const proto::TelemetryMsg& t) {
  if (auto s = writer_->write(telemetry_, time_ns, time_ns, proto::encode_telemetry(t)); !s) return s;
  ++counts_.telemetry;
  return {};
}

Status Recording::task(std::uint64_t time_ns, const proto::TaskMsg& t) {
  if (auto s = writer_->write(task_, time_ns, time_ns, proto::encode_task(t)); !s) return s;
  ++counts_.tasks;
  return {};
}

Status Recording::close() { return writer_->close(); }

}  // namespace grasp::host_record
