#pragma once
// The replay camera's second source (private to grasp_hal): the JPEG frames of one image topic of
// an MCAP recording (grasp-host serve --record; foxglove.CompressedImage messages, see
// grasp/mcap/foxglove.hpp). open() counts them in one pass; jpeg(i) reads on from where the last
// call stopped and reopens the file to go back (the replay plays them in order, so that is a loop
// restart). Memory: one chunk and one frame.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "grasp/mcap/file.hpp"
#include "grasp/mcap/reader.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::hal::detail {

class McapFrameSource {
 public:
  // "camera: replay file X has no frames on /effector/image" when the topic has none.
  static Result<std::unique_ptr<McapFrameSource>> open(const std::filesystem::path& file, std::string topic);
  [[nodiscard]] std::size_t frames() const noexcept { return frames_; }
  [[nodiscard]] const std::string& topic() const noexcept { return topic_; }
  // The JPEG bytes of frame `index % frames()`, valid until the next call.
  Result<std::span<const std::uint8_t>> jpeg(std::size_t index);

 private:
  McapFrameSource(std::filesystem::path file, std::string topic) : file_(std::move(file)), topic_(std::move(topic)) {}
  Status rewind();
  Result<bool> read_next();  // the next frame of the topic into jpeg_; false at the end

  std::filesystem::path file_;
  std::string topic_;
  std::size_t frames_ = 0;
  std::unique_ptr<mcap::FileSource> src_;
  std::unique_ptr<mcap::StreamReader> reader_;
  std::size_t next_ = 0;  // index of the frame read_next() gives
  std::vector<std::uint8_t> jpeg_;
};

}  // namespace grasp::hal::detail
