#include "grasp/control/object_memory.hpp"

#include <algorithm>

namespace grasp::control {

CameraMount camera_mount(const FsmConfig& f) noexcept {
  return CameraMount{f.camera_forward_m, f.camera_up_m, f.camera_tilt_deg, f.camera_hfov_deg, f.camera_vfov_deg};
}

ArmView arm_view(const JointVector& q, const ControllerConfig& c) noexcept {
  ArmView v;
  v.x_m = q[idx(Joint::kGantryX)];
  v.y_m = q[idx(Joint::kGantryY)];
  v.z_m = q[idx(Joint::kGantryZ)];
  v.yaw_deg = q[idx(Joint::kYaw)];
  v.pitch_deg = q[idx(Joint::kPitch)];
  v.s_yaw = c.s_yaw;
  v.s_pitch = c.s_pitch;
  return v;
}

ObjectMemory::ObjectMemory(const FsmConfig& f) noexcept
    : max_attempts_(f.max_object_attempts),
      match_m_(f.object_match_m),
      table_z_m_(f.table_z_m),
      mount_(camera_mount(f)) {}

void ObjectMemory::clear() noexcept {
  count_ = 0;
  next_ = 0;
  current_ = -1;
  given_up_ = 0;
}

std::optional<Eigen::Vector2d> ObjectMemory::table_point_of(const Box& box, const ArmView& view) const noexcept {
  return table_point(view, mount_, box.cx, box.cy, table_z_m_);
}

int ObjectMemory::find(std::uint8_t group, const Eigen::Vector2d& at_m) noexcept {
  int best = -1;
  double best_d2 = match_m_ * match_m_;
  for (std::size_t k = 0; k < count_; ++k) {
    const Record& r = records_[k];
    if (r.group != group) continue;
    const double d2 = (at_m - r.at_m).squaredNorm();
    if (d2 <= best_d2) {
      best = static_cast<int>(k);
      best_d2 = d2;
    }
  }
  if (best >= 0) return best;
  // New object. When the table is full, a record never attempted (a sighting that was never
  // centred, often a false positive) is overwritten first, else the oldest: the cost is at
  // most max_object_attempts more tries at an object already given up.
  std::size_t slot = count_;
  if (count_ < kMaxRecords) {
    ++count_;
  } else {
    slot = next_;
    for (std::size_t k = 0; k < kMaxRecords; ++k) {
      const std::size_t i = (next_ + k) % kMaxRecords;
      if (records_[i].attempts == 0) {
        slot = i;
        break;
      }
    }
    next_ = (slot + 1) % kMaxRecords;
  }
  records_[slot] = Record{group, at_m, 0, 0};
  return static_cast<int>(slot);
}

int ObjectMemory::find(const Observation& o, const ArmView& view) noexcept {
  const std::optional<Eigen::Vector2d> at = table_point_of(o.box, view);
  return at ? find(o.group, *at) : -1;
}

bool ObjectMemory::given_up_at(const Record& r, std::uint32_t station) const noexcept {
  return r.attempts >= max_attempts_ || (r.unreachable_from & (1u << station)) != 0;
}

std::uint32_t ObjectMemory::drop_given_up(const DetectionFrame& in, DetectionFrame& out, const ArmView& view,
                                          std::uint32_t station) const noexcept {
  out.capture_us = in.capture_us;
  out.count = 0;
  std::uint32_t dropped = 0;
  const std::uint32_t n = std::min<std::uint32_t>(in.count, kMaxObservations);
  const double r2 = match_m_ * match_m_;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Observation& o = in.items[i];
    bool given_up = false;
    const std::optional<Eigen::Vector2d> at = is_valid_observation(o) ? table_point_of(o.box, view) : std::nullopt;
    for (std::size_t k = 0; at && k < count_ && !given_up; ++k) {
      const Record& r = records_[k];
      if (static_cast<int>(k) == current_ || r.group != o.group || !given_up_at(r, station)) continue;
      given_up = (*at - r.at_m).squaredNorm() <= r2;
    }
    if (given_up) {
      ++dropped;
    } else {
      out.items[out.count++] = o;
    }
  }
  return dropped;
}

void ObjectMemory::begin_attempt() noexcept {
  if (current_ >= 0) ++records_[static_cast<std::size_t>(current_)].attempts;
}

void ObjectMemory::give_up_current(std::uint32_t station, bool from_this_station_only) noexcept {
  if (!enabled() || current_ < 0) return;
  Record& r = records_[static_cast<std::size_t>(current_)];
  if (from_this_station_only) {
    r.unreachable_from |= 1u << station;
  } else {
    r.attempts = std::max(r.attempts, max_attempts_);
  }
}

bool ObjectMemory::end_attempt(std::uint32_t station) noexcept {
  if (current_ < 0) return false;
  const bool given_up = enabled() && given_up_at(records_[static_cast<std::size_t>(current_)], station);
  if (given_up) ++given_up_;
  current_ = -1;
  return given_up;
}

}  // namespace grasp::control
