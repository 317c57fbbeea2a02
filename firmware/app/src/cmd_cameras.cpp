// grasp-fw list-cameras and probe (cmd_cameras.hpp).
#include "cmd_cameras.hpp"

#include <cstdio>
#include <filesystem>
#include <vector>

#include <fmt/format.h>

#include "grasp/app/backends.hpp"
#include "grasp/app/camera_report.hpp"
#include "grasp/image/file.hpp"
#include "grasp/image/jpeg.hpp"
#if GRASP_HAVE_LIBCAMERA
#include "grasp/hal/libcamera_camera.hpp"
#endif

namespace grasp::app {

namespace {

struct ProbeCamera {
  CameraId id;
  const CameraSettings* settings;
  std::unique_ptr<hal::Camera> camera;
  hal::CameraConfig applied;
  bool started = false;
};

std::string name_of(CameraId id) { return "camera " + std::string(to_string(id)); }

int probe_servo(const FwConfig& cfg, hal::Clock& clock) {
  auto servo = make_hardware_servo(cfg.servo, clock);
  if (!servo) {
    std::string_view what = servo.error().message;  // the backends already say "servo: "
    if (what.rfind("servo: ", 0) != 0) std::printf("servo: ");
    std::printf("%.*s\n", static_cast<int>(what.size()), what.data());
    return 1;
  }
  std::printf("servo: ok, %zu channels\n", (*servo)->channel_count());
  return 0;
}

std::string device_of(const ProbeCamera& c) {
  const std::string device = c.camera->device();
  if (!device.empty()) return "libcamera " + device;
  if (c.settings->backend == CameraBackend::kReplay) return "replay " + c.settings->replay_dir;
  return "device";
}

// Opens all the cameras together (the daemon's factory), then configures each as `run` does.
std::vector<ProbeCamera> open_cameras(const FwConfig& cfg, hal::Clock& clock, int& failures) {
  std::vector<OpenedCamera> opened = open_hardware_cameras(cfg, clock);
  auto next_opened = opened.begin();
  std::vector<ProbeCamera> out;
  for (auto [settings, id] :
       {std::pair{&cfg.effector_camera, CameraId::kEffector}, std::pair{&cfg.shelf_camera, CameraId::kShelf}}) {
    if (settings->backend == CameraBackend::kNone) continue;
    if (settings->backend == CameraBackend::kSim) {
      std::printf("%s: camera backend sim: no hardware to open; the simulator provides it\n", name_of(id).c_str());
      ++failures;
      continue;
    }
    OpenedCamera& o = *(next_opened++);
    if (!o.camera) {
      std::printf("%s\n", o.camera.error().message.c_str());
      ++failures;
      continue;
    }
    ProbeCamera c{id, settings, std::move(*o.camera), {}};
    auto applied = c.camera->configure(settings->capture);
    if (!applied) {
      std::printf("%s: %s\n", name_of(id).c_str(), applied.error().message.c_str());
      ++failures;
      continue;
    }
    c.applied = *applied;
    std::printf("%s: ok, %s, %ux%u %s\n", name_of(id).c_str(), device_of(c).c_str(), applied->width, applied->height,
                std::string(hal::to_string(applied->format)).c_str());
    out.push_back(std::move(c));
  }
  return out;
}

// One frame after the first half second of frames (auto exposure settles), as a JPEG file.
Status snapshot_one(ProbeCamera& c, image::JpegEncoder& encoder, const std::filesystem::path& file) {
  const int skip = static_cast<int>(c.applied.fps / 2.0);
  for (int i = 0;; ++i) {
    auto f = c.camera->next_frame(3'000'000);
    if (!f) return f.error();
    if (i < skip) {
      c.camera->release(*f);
      continue;
    }
    auto jpeg = encoder.encode(hal::image_view(*f));
    Status written = jpeg ? image::write_file(file, *jpeg) : Status(jpeg.error());
    c.camera->release(*f);
    if (!written) return written;
    std::printf("%s: snapshot %s (%ux%u, %zu bytes)\n", name_of(c.id).c_str(), file.string().c_str(), f->width,
                f->height, jpeg->size());
    return {};
  }
}

// All the cameras stream at the same time, as under `run`, while each gives one frame.
int take_snapshots(std::vector<ProbeCamera>& cams, const std::filesystem::path& dir, int quality) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::printf("snapshot: cannot create %s: %s\n", dir.string().c_str(), ec.message().c_str());
    return 1;
  }
  auto encoder = image::JpegEncoder::create(quality);
  if (!encoder) {
    std::printf("snapshot: %s\n", encoder.error().message.c_str());
    return 1;
  }
  int failures = 0;
  for (auto& c : cams) {
    if (Status s = c.camera->start(); !s) {
      std::printf("%s: snapshot: %s\n", name_of(c.id).c_str(), s.error().message.c_str());
      ++failures;
      continue;
    }
    c.started = true;
  }
  for (auto& c : cams) {
    if (!c.started) continue;
    const auto file = dir / (std::string(to_string(c.id)) + ".jpg");
    if (Status s = snapshot_one(c, **encoder, file); !s) {
      std::printf("%s: snapshot: %s\n", name_of(c.id).c_str(), s.error().message.c_str());
      ++failures;
    }
  }
  for (auto& c : cams) c.camera->stop();
  return failures;
}

}  // namespace

int run_list_cameras() {
#if GRASP_HAVE_LIBCAMERA
  auto manager = hal::acquire_libcamera_manager();
  if (!manager) {
    fmt::print(stderr, "list-cameras: {}\n", manager.error().message);
    return kExitRuntime;
  }
  auto cameras = hal::list_libcamera_cameras(**manager);
  if (!cameras) {
    fmt::print(stderr, "list-cameras: {}\n", cameras.error().message);
    return kExitRuntime;
  }
  std::fputs(format_camera_list(*cameras, hal::libcamera_version()).c_str(), stdout);
  return kExitOk;
#else
  fmt::print(stderr, "list-cameras: this grasp-fw was built without libcamera\n");
  return kExitRuntime;
#endif
}

int run_probe(const RunOptions& options, const std::string& snapshot_dir) {
  RunOptions probe_options = options;
  probe_options.require_calibrations = false;  // probe comes before calibrating in the bring-up
  const auto loaded = load_daemon_config(probe_options);
  if (!loaded.config) {
    for (const auto& e : loaded.errors) fmt::print(stderr, "{}: {}\n", options.config_path, e);
    return kExitConfig;
  }
  const FwConfig& cfg = loaded.config->fw;
  hal::SteadyClock clock;
  int failures = probe_servo(cfg, clock);
  std::vector<ProbeCamera> cams = open_cameras(cfg, clock, failures);
  if (!snapshot_dir.empty()) failures += take_snapshots(cams, snapshot_dir, cfg.jpeg_quality);
  std::fflush(stdout);
  return failures == 0 ? kExitOk : 3;
}

}  // namespace grasp::app
