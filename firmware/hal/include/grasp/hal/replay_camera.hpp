#pragma once
// Replay camera: plays a folder of JPEG/PNG frames (sorted by file name), or the frames of one
// camera in an MCAP recording (grasp-host serve --record: a path ending in .mcap), in a loop, paced by the
// Clock at the configured fps. Frames are decoded on demand (grasp::image: libjpeg-turbo, libpng)
// into one reused buffer, and converted to the requested format (RGB, BGR or I420). configure() reports
// the size of the first image; images of other sizes are rejected when reached (kInvalidArgument).
// Holds one frame at a time: next_frame() before release() of the previous one is an error.

#include <filesystem>
#include <memory>
#include <string>

#include "grasp/hal/camera.hpp"
#include "grasp/hal/clock.hpp"

namespace grasp::hal {

struct ReplayOptions {
  std::filesystem::path folder;                // a folder of frames, or an .mcap file
  std::string mcap_topic = "/effector/image";  // the image topic played from an .mcap file
  bool loop = true;                            // otherwise next_frame gives kNotFound after the last
  std::uint32_t max_pixels = 4096 * 4096;      // refuse larger images before allocating
};

class ReplayCamera final : public Camera {
 public:
  // Lists the folder; "camera: replay folder /x has no .jpg/.jpeg/.png frames" if empty/absent.
  static Result<std::unique_ptr<ReplayCamera>> create(Clock& clock, ReplayOptions options);
  ~ReplayCamera() override;

  Result<CameraConfig> configure(const CameraConfig& requested) override;
  Status start() override;
  Result<FrameView> next_frame(std::int64_t timeout_us) override;
  void release(const FrameView& frame) noexcept override;
  void stop() noexcept override;

  [[nodiscard]] std::size_t frame_files() const noexcept;

 private:
  struct Impl;
  explicit ReplayCamera(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace grasp::hal
