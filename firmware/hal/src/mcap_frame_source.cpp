#include "mcap_frame_source.hpp"

#include "grasp/mcap/foxglove.hpp"

namespace grasp::hal::detail {

namespace {
Error camera_error(const Error& e, const std::filesystem::path& file) {
  return make_error(e.code, "camera: replay file " + file.string() + ": " + e.message);
}
}  // namespace

Result<std::unique_ptr<McapFrameSource>> McapFrameSource::open(const std::filesystem::path& file, std::string topic) {
  std::unique_ptr<McapFrameSource> s(new McapFrameSource(file, std::move(topic)));
  if (auto st = s->rewind(); !st) return st.error();
  for (;;) {
    auto more = s->read_next();
    if (!more) return more.error();
    if (!*more) break;
  }
  s->frames_ = s->next_;
  if (s->frames_ == 0) {
    return make_error(ErrorCode::kNotFound, "camera: replay file " + file.string() + " has no frames on " + s->topic_);
  }
  if (auto st = s->rewind(); !st) return st.error();
  return s;
}

Status McapFrameSource::rewind() {
  reader_.reset();
  auto src = mcap::FileSource::open(file_.string());
  if (!src) return make_error(src.error().code, "camera: " + src.error().message);
  src_ = std::move(*src);
  reader_ = std::make_unique<mcap::StreamReader>(*src_);
  next_ = 0;
  return {};
}

Result<bool> McapFrameSource::read_next() {
  for (;;) {
    auto m = reader_->next();
    if (!m) return camera_error(m.error(), file_);
    if (!*m) return false;
    const auto ch = reader_->channels().find((*m)->channel_id);
    if (ch == reader_->channels().end() || ch->second.topic != topic_) continue;
    auto img = mcap::parse_compressed_image((*m)->data);
    if (!img) return camera_error(img.error(), file_);
    jpeg_ = std::move(img->data);
    ++next_;
    return true;
  }
}

Result<std::span<const std::uint8_t>> McapFrameSource::jpeg(std::size_t index) {
  const std::size_t want = index % frames_;
  if (want + 1 < next_) {  // behind: start over (the loop's restart)
    if (auto st = rewind(); !st) return st.error();
  }
  while (next_ < want + 1) {
    auto more = read_next();
    if (!more) return more.error();
    if (!*more) return make_error(ErrorCode::kTruncated, "camera: replay file " + file_.string() + " changed");
  }
  return std::span<const std::uint8_t>(jpeg_);
}

}  // namespace grasp::hal::detail
