#include "grasp/hal/replay_camera.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "grasp/image/decode.hpp"
#include "grasp/image/file.hpp"
#include "mcap_frame_source.hpp"

namespace grasp::hal {

namespace fs = std::filesystem;

struct ReplayCamera::Impl {
  Clock* clock = nullptr;
  ReplayOptions options;
  std::vector<fs::path> files;
  std::unique_ptr<detail::McapFrameSource> mcap;  // instead of files, for an .mcap recording
  CameraConfig config;
  bool configured = false;
  bool running = false;
  bool held = false;
  std::int64_t start_us = 0;
  std::int64_t period_us = 33'333;
  std::uint64_t sequence = 0;
  std::vector<std::uint8_t> pixels;  // reused: the frame handed out
  image::RgbImage decoded;           // reused: the file's pixels

  [[nodiscard]] std::size_t frames() const { return mcap ? mcap->frames() : files.size(); }
  // Frame `index` of the replay (modulo its length) from either source, and its name for errors.
  Status load(std::size_t index, image::RgbImage& out);
  [[nodiscard]] std::string frame_name(std::size_t index) const;
};

namespace {

std::uint8_t clamp_u8(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// RGB -> I420 with JFIF (full-range BT.601) coefficients, which is what JPEG uses, so an
// encode/decode round trip preserves colours. Chroma is the mean of each 2x2 block.
// The pixel cap is the replay's only bound; the file-size cap fits an uncompressed 16-bit RGBA PNG
// of that many pixels, so no image the cap admits is refused for its file size.
image::DecodeLimits replay_limits(std::uint32_t max_pixels) {
  image::DecodeLimits l;
  l.max_width = max_pixels;
  l.max_height = max_pixels;
  l.max_pixels = max_pixels;
  const std::uint64_t bytes = 9ULL * max_pixels + (1ULL << 20);
  l.max_bytes = static_cast<std::size_t>(std::min<std::uint64_t>(bytes, std::numeric_limits<std::size_t>::max()));
  l.allow_progressive = true;  // local files, not network frames
  return l;
}

Status decode_frame_file(const fs::path& file, std::uint32_t max_pixels, image::RgbImage& out) {
  if (auto st = image::read_image_file(file, replay_limits(max_pixels), out); !st) {
    return make_error(st.error().code, "camera: " + st.error().message);
  }
  return {};
}

void rgb_to_i420(const image::RgbImage& src, std::uint8_t* y, std::uint8_t* u, std::uint8_t* v) {
  const std::uint32_t w = src.width, h = src.height, cw = (w + 1) / 2, ch = (h + 1) / 2;
  for (std::uint32_t r = 0; r < h; ++r) {
    for (std::uint32_t c = 0; c < w; ++c) {
      const std::uint8_t* p = &src.pixels[(static_cast<std::size_t>(r) * w + c) * 3];
      y[static_cast<std::size_t>(r) * w + c] = clamp_u8(0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]);
    }
  }
  for (std::uint32_t r = 0; r < ch; ++r) {
    for (std::uint32_t c = 0; c < cw; ++c) {
      double sr = 0, sg = 0, sb = 0;
      int n = 0;
      for (std::uint32_t dr = 0; dr < 2; ++dr) {
        for (std::uint32_t dc = 0; dc < 2; ++dc) {
          const std::uint32_t rr = 2 * r + dr, cc = 2 * c + dc;
          if (rr >= h || cc >= w) continue;
          const std::uint8_t* p = &src.pixels[(static_cast<std::size_t>(rr) * w + cc) * 3];
          sr += p[0];
          sg += p[1];
          sb += p[2];
          ++n;
        }
      }
      sr /= n;
      sg /= n;
      sb /= n;
      u[static_cast<std::size_t>(r) * cw + c] = clamp_u8(128.0 - 0.168736 * sr - 0.331264 * sg + 0.5 * sb);
      v[static_cast<std::size_t>(r) * cw + c] = clamp_u8(128.0 + 0.5 * sr - 0.418688 * sg - 0.081312 * sb);
    }
  }
}

}  // namespace

Status ReplayCamera::Impl::load(std::size_t index, image::RgbImage& out) {
  if (!mcap) return decode_frame_file(files[index % files.size()], options.max_pixels, out);
  auto jpeg = mcap->jpeg(index);
  if (!jpeg) return jpeg.error();
  if (auto st = image::decode_image(*jpeg, replay_limits(options.max_pixels), out); !st) {
    return make_error(st.error().code, "camera: " + frame_name(index) + ": " + st.error().message);
  }
  return {};
}

std::string ReplayCamera::Impl::frame_name(std::size_t index) const {
  if (!mcap) return files[index % files.size()].string();
  return options.folder.string() + " frame " + std::to_string(index % mcap->frames());
}

Result<std::unique_ptr<ReplayCamera>> ReplayCamera::create(Clock& clock, ReplayOptions options) {
  std::error_code ec;
  if (options.folder.extension() == ".mcap" && fs::is_regular_file(options.folder, ec)) {
    auto src = detail::McapFrameSource::open(options.folder, options.mcap_topic);
    if (!src) return src.error();
    auto impl = std::make_unique<Impl>();
    impl->clock = &clock;
    impl->mcap = std::move(*src);
    impl->options = std::move(options);
    return std::unique_ptr<ReplayCamera>(new ReplayCamera(std::move(impl)));
  }
  if (!fs::is_directory(options.folder, ec)) {
    return make_error(ErrorCode::kNotFound, "camera: replay folder " + options.folder.string() + " not found");
  }
  auto impl = std::make_unique<Impl>();
  impl->clock = &clock;
  for (const auto& entry : fs::directory_iterator(options.folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string e = entry.path().extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (e == ".jpg" || e == ".jpeg" || e == ".png") impl->files.push_back(entry.path());
  }
  if (impl->files.empty()) {
    return make_error(ErrorCode::kNotFound,
                      "camera: replay folder " + options.folder.string() + " has no .jpg/.jpeg/.png frames");
  }
  std::sort(impl->files.begin(), impl->files.end());
  impl->options = std::move(options);
  return std::unique_ptr<ReplayCamera>(new ReplayCamera(std::move(impl)));
}

ReplayCamera::ReplayCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ReplayCamera::~ReplayCamera() = default;

std::size_t ReplayCamera::frame_files() const noexcept { return impl_->frames(); }

Result<CameraConfig> ReplayCamera::configure(const CameraConfig& requested) {
  if (impl_->running) return make_error(ErrorCode::kInvalidArgument, "camera: configure() while running; stop() first");
  if (!(requested.fps > 0.0 && requested.fps <= 1000.0)) {
    return make_error(ErrorCode::kInvalidArgument, "camera: fps must be in (0, 1000]");
  }
  image::RgbImage& first = impl_->decoded;
  if (auto st = impl_->load(0, first); !st) return st.error();
  impl_->config = requested;
  impl_->config.width = first.width;
  impl_->config.height = first.height;
  impl_->period_us = static_cast<std::int64_t>(std::llround(1e6 / requested.fps));
  const std::size_t w = first.width, h = first.height;
  impl_->pixels.resize(requested.format == PixelFormat::kYuv420 ? w * h + 2 * ((w + 1) / 2) * ((h + 1) / 2)
                                                                : w * h * 3);
  impl_->configured = true;
  return impl_->config;
}

Status ReplayCamera::start() {
  if (!impl_->configured) return make_error(ErrorCode::kInvalidArgument, "camera: start() before configure()");
  impl_->running = true;
  impl_->sequence = 0;
  impl_->start_us = impl_->clock->now_us();
  return {};
}

Result<FrameView> ReplayCamera::next_frame(std::int64_t timeout_us) {
  Impl& m = *impl_;
  if (!m.running) return make_error(ErrorCode::kInvalidArgument, "camera: next_frame() while stopped");
  if (m.held) return make_error(ErrorCode::kInvalidArgument, "camera: replay holds one frame; release() it first");
  if (!m.options.loop && m.sequence >= m.frames()) {
    return make_error(ErrorCode::kNotFound,
                      "camera: replay reached the last of " + std::to_string(m.frames()) + " frames");
  }
  const std::int64_t due = m.start_us + static_cast<std::int64_t>(m.sequence) * m.period_us;
  const std::int64_t now = m.clock->now_us();
  if (due > now + timeout_us) {
    m.clock->sleep_until_us(now + timeout_us);
    return make_error(ErrorCode::kTimeout, "camera: no replay frame within the timeout");
  }
  m.clock->sleep_until_us(due);
  if (auto st = m.load(m.sequence, m.decoded); !st) return st.error();
  const image::RgbImage& img = m.decoded;
  if (img.width != m.config.width || img.height != m.config.height) {
    return make_error(ErrorCode::kInvalidArgument, "camera: " + m.frame_name(m.sequence) + " is " +
                                                       std::to_string(img.width) + "x" + std::to_string(img.height) +
                                                       ", the replay is " + std::to_string(m.config.width) + "x" +
                                                       std::to_string(m.config.height));
  }
  FrameView f;
  f.format = m.config.format;
  f.width = m.config.width;
  f.height = m.config.height;
  const std::size_t w = f.width, h = f.height;
  switch (m.config.format) {
    case PixelFormat::kRgb24:
      std::copy(img.pixels.begin(), img.pixels.end(), m.pixels.begin());
      break;
    case PixelFormat::kBgr24:
      for (std::size_t i = 0; i < w * h; ++i) {
        m.pixels[3 * i] = img.pixels[3 * i + 2];
        m.pixels[3 * i + 1] = img.pixels[3 * i + 1];
        m.pixels[3 * i + 2] = img.pixels[3 * i];
      }
      break;
    case PixelFormat::kYuv420: {
      const std::size_t cw = (w + 1) / 2, ch = (h + 1) / 2;
      rgb_to_i420(img, m.pixels.data(), m.pixels.data() + w * h, m.pixels.data() + w * h + cw * ch);
      f.planes = {m.pixels.data(), m.pixels.data() + w * h, m.pixels.data() + w * h + cw * ch};
      f.strides_bytes = {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(cw), static_cast<std::uint32_t>(cw)};
      break;
    }
  }
  if (m.config.format != PixelFormat::kYuv420) {
    f.planes = {m.pixels.data(), nullptr, nullptr};
    f.strides_bytes = {static_cast<std::uint32_t>(w * 3), 0, 0};
  }
  f.capture_time_us = m.clock->now_us();
  f.sequence = m.sequence++;
  f.slot = 0;
  m.held = true;
  return f;
}

void ReplayCamera::release(const FrameView&) noexcept { impl_->held = false; }

void ReplayCamera::stop() noexcept {
  impl_->running = false;
  impl_->held = false;
}

}  // namespace grasp::hal
