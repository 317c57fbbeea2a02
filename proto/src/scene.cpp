#include "grasp/proto/scene.hpp"

namespace grasp {

std::string_view to_string(CameraId id) noexcept {
  switch (id) {
    case CameraId::kEffector:
      return "effector";
    case CameraId::kShelf:
      return "shelf";
  }
  return "unknown";
}

bool parse_camera_id(std::string_view text, CameraId& out) noexcept {
  if (text == "effector") {
    out = CameraId::kEffector;
    return true;
  }
  if (text == "shelf") {
    out = CameraId::kShelf;
    return true;
  }
  return false;
}

}  // namespace grasp
