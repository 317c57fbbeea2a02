// libcamera backend: one camera's capture (the manager, listing and selection are in
// libcamera_manager.cpp). Builds against Debian's 0.0.3 and >= 0.2 (Raspberry Pi OS):
//  - 0.0.3 generateConfiguration takes StreamRoles (a vector); 0.1+ takes Span<const StreamRole>.
//    Passing a std::vector works for both.
//  - 0.0.3..0.1 rotate with CameraConfiguration::transform; 0.2+ with ::orientation.
#include <sys/mman.h>

#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>

#include <libcamera/libcamera.h>
#include <libcamera/version.h>

#include "libcamera_internal.hpp"

#define GRASP_LIBCAMERA_AT_LEAST(maj, min) \
  (LIBCAMERA_VERSION_MAJOR > (maj) || (LIBCAMERA_VERSION_MAJOR == (maj) && LIBCAMERA_VERSION_MINOR >= (min)))

namespace grasp::hal {

namespace lc = libcamera;

namespace {

struct MappedBuffer {
  std::array<const std::uint8_t*, 3> planes{};
  std::vector<std::pair<void*, std::size_t>> maps;
};

class LibcameraCamera final : public Camera {
 public:
  LibcameraCamera(std::shared_ptr<LibcameraManager> cm, std::shared_ptr<lc::Camera> cam, LibcameraOptions options,
                  std::string device)
      : cm_(std::move(cm)), cam_(std::move(cam)), options_(std::move(options)), device_(std::move(device)) {}
  LibcameraCamera(const LibcameraCamera&) = delete;
  LibcameraCamera& operator=(const LibcameraCamera&) = delete;

  // The camera goes before the manager (cm_ is the first member, so it is destroyed last).
  ~LibcameraCamera() override {
    stop();
    free_buffers();
    cam_->release();
    cam_.reset();
  }

  Result<CameraConfig> configure(const CameraConfig& requested) override {
    if (running_)
      return make_error(ErrorCode::kInvalidArgument, options_.name + ": configure() while running; stop() first");
    if (!(requested.fps > 0.0 && requested.fps <= 240.0)) {
      return make_error(ErrorCode::kInvalidArgument, options_.name + ": fps must be in (0, 240]");
    }
    free_buffers();
    std::vector<lc::StreamRole> roles{lc::StreamRole::VideoRecording};
    config_ = cam_->generateConfiguration(roles);
    if (!config_ || config_->empty()) {
      return make_error(ErrorCode::kUnsupported, options_.name + ": " + cam_->id() + " offers no video stream");
    }
    lc::StreamConfiguration& sc = config_->at(0);
    // formats::RGB888 is B,G,R in memory and BGR888 is R,G,B (DRM fourcc naming).
    switch (requested.format) {
      case PixelFormat::kYuv420:
        sc.pixelFormat = lc::formats::YUV420;
        break;
      case PixelFormat::kBgr24:
        sc.pixelFormat = lc::formats::RGB888;
        break;
      case PixelFormat::kRgb24:
        sc.pixelFormat = lc::formats::BGR888;
        break;
    }
    sc.size = lc::Size(requested.width, requested.height);
    sc.bufferCount = options_.buffer_count;
    if (options_.rotate_180) {
#if GRASP_LIBCAMERA_AT_LEAST(0, 2)
      config_->orientation = lc::Orientation::Rotate180;
#else
      config_->transform = lc::Transform::Rot180;
#endif
    }
    if (config_->validate() == lc::CameraConfiguration::Invalid) {
      return make_error(ErrorCode::kUnsupported,
                        options_.name + ": " + cam_->id() + " rejects " + std::to_string(requested.width) + "x" +
                            std::to_string(requested.height) + " " + std::string(to_string(requested.format)));
    }
    PixelFormat got = requested.format;
    if (sc.pixelFormat == lc::formats::YUV420)
      got = PixelFormat::kYuv420;
    else if (sc.pixelFormat == lc::formats::RGB888)
      got = PixelFormat::kBgr24;
    else if (sc.pixelFormat == lc::formats::BGR888)
      got = PixelFormat::kRgb24;
    else
      return make_error(ErrorCode::kUnsupported,
                        options_.name + ": " + cam_->id() + " only offers " + sc.pixelFormat.toString());
    if (cam_->configure(config_.get()) < 0) {
      return make_error(ErrorCode::kIo, options_.name + ": configuring " + cam_->id() + " failed");
    }
    stream_ = sc.stream();
    stride_ = sc.stride;
    applied_ = requested;
    applied_.width = sc.size.width;
    applied_.height = sc.size.height;
    applied_.format = got;
    if (Status s = allocate(); !s) return s.error();
    return applied_;
  }

  Status start() override {
    if (running_) return {};
    if (!stream_) return make_error(ErrorCode::kInvalidArgument, options_.name + ": start() before configure()");
    lc::ControlList controls(lc::controls::controls);
    const auto frame_us = static_cast<std::int64_t>(1e6 / applied_.fps);
    const std::array<std::int64_t, 2> limits{frame_us, frame_us};
    controls.set(lc::controls::FrameDurationLimits, lc::Span<const std::int64_t, 2>(limits));
    cam_->requestCompleted.connect(this, &LibcameraCamera::on_request_completed);
    if (cam_->start(&controls) < 0) {
      cam_->requestCompleted.disconnect(this, &LibcameraCamera::on_request_completed);
      return make_error(ErrorCode::kIo, options_.name + ": starting " + cam_->id() + " failed");
    }
    running_ = true;
    for (std::size_t i = 0; i < requests_.size(); ++i) {
      if (held_[i]) continue;
      requests_[i]->reuse(lc::Request::ReuseBuffers);
      if (cam_->queueRequest(requests_[i].get()) < 0)
        return make_error(ErrorCode::kIo, options_.name + ": queueRequest failed");
    }
    return {};
  }

  Result<FrameView> next_frame(std::int64_t timeout_us) override {
    if (!running_) return make_error(ErrorCode::kInvalidArgument, options_.name + ": next_frame() while stopped");
    lc::Request* req = wait_completed(timeout_us);
    if (!req) {
      // rpicam-apps restarts the camera when frames stop (a wedged sensor or ISP); do it once.
      stop();
      ++restarts_;
      if (Status s = start(); !s) return s.error();
      req = wait_completed(timeout_us);
      if (!req)
        return make_error(ErrorCode::kTimeout,
                          options_.name + ": " + cam_->id() + " delivered no frame (restarted once)");
    }
    const auto slot = static_cast<std::uint32_t>(req->cookie());
    const lc::FrameBuffer* fb = req->findBuffer(stream_);
    FrameView f;
    f.format = applied_.format;
    f.width = applied_.width;
    f.height = applied_.height;
    f.planes = mapped_[slot].planes;
    if (f.format == PixelFormat::kYuv420) {
      f.strides_bytes = {stride_, stride_ / 2, stride_ / 2};
    } else {
      f.strides_bytes = {stride_, 0, 0};
    }
    f.capture_time_us = static_cast<std::int64_t>(fb->metadata().timestamp / 1000);
    f.sequence = fb->metadata().sequence;
    f.slot = slot;
    held_[slot] = true;
    return f;
  }

  void release(const FrameView& frame) noexcept override {
    if (frame.slot >= requests_.size() || !held_[frame.slot]) return;
    held_[frame.slot] = false;
    if (!running_) return;
    lc::Request* req = requests_[frame.slot].get();
    req->reuse(lc::Request::ReuseBuffers);
    cam_->queueRequest(req);
  }

  [[nodiscard]] std::string device() const override { return device_; }

  void stop() noexcept override {
    if (!running_) return;
    running_ = false;
    cam_->stop();
    cam_->requestCompleted.disconnect(this, &LibcameraCamera::on_request_completed);
    std::lock_guard lock(mu_);
    completed_.clear();
  }

 private:
  // libcamera's thread: never block here, just hand the request over.
  void on_request_completed(lc::Request* req) {
    if (req->status() == lc::Request::RequestCancelled) return;
    {
      std::lock_guard lock(mu_);
      completed_.push_back(req);
    }
    cv_.notify_one();
  }

  lc::Request* wait_completed(std::int64_t timeout_us) {
    std::unique_lock lock(mu_);
    if (!cv_.wait_for(lock, std::chrono::microseconds(timeout_us), [&] { return !completed_.empty(); })) return nullptr;
    lc::Request* req = completed_.front();
    completed_.pop_front();
    return req;
  }

  Status allocate() {
    allocator_ = std::make_unique<lc::FrameBufferAllocator>(cam_);
    if (allocator_->allocate(stream_) < 0)
      return make_error(ErrorCode::kIo, options_.name + ": buffer allocation failed");
    const auto& buffers = allocator_->buffers(stream_);
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      lc::FrameBuffer* fb = buffers[i].get();
      auto req = cam_->createRequest(i);
      if (!req || req->addBuffer(stream_, fb) < 0)
        return make_error(ErrorCode::kIo, options_.name + ": cannot create request");
      // Planes of one buffer often share a dmabuf fd: map each fd once, up to max(offset+length).
      MappedBuffer mb;
      std::map<int, std::size_t> extent;
      for (const auto& p : fb->planes()) {
        auto& e = extent[p.fd.get()];
        e = std::max<std::size_t>(e, static_cast<std::size_t>(p.offset) + p.length);
      }
      std::map<int, const std::uint8_t*> base;
      for (const auto& [fd, len] : extent) {
        void* m = mmap(nullptr, len, PROT_READ, MAP_SHARED, fd, 0);
        if (m == MAP_FAILED) return make_error(ErrorCode::kIo, options_.name + ": mmap of a frame buffer failed");
        mb.maps.emplace_back(m, len);
        base[fd] = static_cast<const std::uint8_t*>(m);
      }
      const auto& planes = fb->planes();
      for (std::size_t p = 0; p < planes.size() && p < 3; ++p)
        mb.planes[p] = base[planes[p].fd.get()] + planes[p].offset;
      if (applied_.format == PixelFormat::kYuv420 && planes.size() == 1) {
        // Single-plane I420 (some UVC pipelines): chroma follows luma in the same plane.
        const std::size_t y_size = static_cast<std::size_t>(stride_) * applied_.height;
        mb.planes[1] = mb.planes[0] + y_size;
        mb.planes[2] = mb.planes[1] + y_size / 4;
      }
      mapped_.push_back(std::move(mb));
      requests_.push_back(std::move(req));
    }
    held_.assign(requests_.size(), false);
    return {};
  }

  void free_buffers() {
    for (auto& mb : mapped_) {
      for (auto& [p, len] : mb.maps) munmap(p, len);
    }
    mapped_.clear();
    requests_.clear();
    held_.clear();
    if (allocator_ && stream_) allocator_->free(stream_);
    allocator_.reset();
  }

  std::shared_ptr<LibcameraManager> cm_;
  std::shared_ptr<lc::Camera> cam_;
  LibcameraOptions options_;
  std::string device_;
  std::unique_ptr<lc::CameraConfiguration> config_;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  lc::Stream* stream_ = nullptr;
  unsigned stride_ = 0;
  CameraConfig applied_;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  std::vector<MappedBuffer> mapped_;
  std::vector<bool> held_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<lc::Request*> completed_;
  bool running_ = false;
  unsigned restarts_ = 0;
};

}  // namespace

std::unique_ptr<Camera> make_libcamera_camera(std::shared_ptr<LibcameraManager> manager,
                                              std::shared_ptr<lc::Camera> camera, LibcameraOptions options,
                                              std::string device) {
  return std::make_unique<LibcameraCamera>(std::move(manager), std::move(camera), std::move(options),
                                           std::move(device));
}

}  // namespace grasp::hal
