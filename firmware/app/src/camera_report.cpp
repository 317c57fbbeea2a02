#include "grasp/app/camera_report.hpp"

#include <algorithm>

namespace grasp::app {

namespace {

std::string size_text(hal::CameraSize s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

std::string format_line(const hal::CameraFormatInfo& f) {
  std::string line = f.pixel_format + ":";
  const bool has_range = f.max_size.width > 0 && f.max_size.height > 0;
  if (has_range) {
    line += ' ';
    line += size_text(f.min_size);
    line += " to ";
    line += size_text(f.max_size);
  }
  if (!f.sizes.empty()) {
    line += has_range ? "; sizes " : " sizes ";
    for (std::size_t i = 0; i < f.sizes.size(); ++i) {
      if (i > 0) line += ", ";
      line += size_text(f.sizes[i]);
    }
  }
  return line;
}

}  // namespace

std::string suggested_selector(const std::vector<hal::CameraDescriptor>& cameras, std::size_t i) {
  const hal::CameraDescriptor& c = cameras[i];
  const auto same_model =
      std::count_if(cameras.begin(), cameras.end(), [&](const hal::CameraDescriptor& o) { return o.model == c.model; });
  if (!c.model.empty() && same_model == 1) return "\"camera_model\": \"" + c.model + "\"";
  return "\"camera_id\": \"" + c.id + "\"";
}

std::string format_camera_list(const std::vector<hal::CameraDescriptor>& cameras, std::string_view libcamera_version) {
  std::string out;
  if (cameras.empty()) {
    out += "no cameras found (libcamera " + std::string(libcamera_version) + ", checked /dev/media* and /dev/video*)\n";
    out += "  PiCam on the CSI port: camera_auto_detect=1 in /boot/firmware/config.txt, ribbon seated, reboot\n";
    out += "  USB webcam: plugged in? `lsusb` lists it; libcamera drives it through its UVC pipeline\n";
    return out;
  }
  out += std::to_string(cameras.size()) + (cameras.size() == 1 ? " camera" : " cameras") + " (libcamera " +
         std::string(libcamera_version) + "):\n";
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const hal::CameraDescriptor& c = cameras[i];
    out += '[';
    out += std::to_string(i);
    out += "] id: " + c.id + "\n";
    out += "    model: " + (c.model.empty() ? std::string("(none)") : c.model) + "\n";
    out += "    location: " + (c.location ? std::string(hal::to_string(*c.location)) : std::string("unknown")) + "\n";
    out += "    select with: " + suggested_selector(cameras, i) + "\n";
    if (c.formats.empty()) out += "    (no video formats reported)\n";
    for (const auto& f : c.formats) out += "    " + format_line(f) + "\n";
  }
  return out;
}

}  // namespace grasp::app
