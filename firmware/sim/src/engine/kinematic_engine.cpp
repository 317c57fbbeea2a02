#include "kinematic_engine.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::sim {

double KinematicEngine::jaw_opening_m(const SimArm& arm, const SceneState& s) const noexcept {
  const double open = g_.opening_m(arm.joints().claw);
  return s.held ? std::max(open, held_width_m_) : open;
}

void KinematicEngine::substep(const SimArm& arm, double prev_open_m, double /*dt_s*/, SceneState& s) noexcept {
  const double open = g_.opening_m(arm.joints().claw);
  update_grasp(arm, prev_open_m, open, s);
  if (s.held) s.objects[*s.held].pose = claw(arm) * held_relative_;
}

void KinematicEngine::reset_arm(const SimArm& arm, SceneState& s) noexcept {
  closing_ = false;
  if (s.held) s.objects[*s.held].pose = claw(arm) * held_relative_;
}

void KinematicEngine::place_object(std::size_t /*index*/, SceneState& /*s*/) noexcept {}

void KinematicEngine::update_grasp(const SimArm& arm, double prev_open_m, double open_m, SceneState& s) noexcept {
  if (s.held) {
    if (open_m > held_width_m_ + 0.002) release_held(arm, s);
    return;
  }
  if (open_m >= prev_open_m) {
    closing_ = false;
    return;
  }
  if (!closing_) {
    closing_ = true;
    closing_start_open_m_ = prev_open_m;
  }
  // The jaws touch an object when the gap shrinks through its width. Among the objects in
  // reach, the nearest to the jaw midpoint decides (it is the one the jaws close on).
  const Pose c = claw(arm);
  int best = -1;
  double best_d = 1e9;
  CaptureCheck best_check;
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const ObjectState& o = s.objects[i];
    if (o.support == Support::kHeld || o.support == Support::kFloor) continue;
    const CaptureCheck chk = check_capture(g_, c, *o.spec, o.pose, closing_start_open_m_);
    const double d = chk.offset_m.norm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
      best_check = chk;
    }
  }
  if (best < 0) return;
  const bool contact = best_check.width_m < prev_open_m && best_check.width_m >= open_m;
  if (best_check.captured() && contact) {
    s.held = static_cast<std::size_t>(best);
    ObjectState& o = s.objects[*s.held];
    held_relative_ = c.inverse() * o.pose;
    held_width_m_ = best_check.width_m;
    held_claw_yaw_deg_ = arm.joints().yaw_deg;
    o.support = Support::kHeld;
    o.shelf = -1;
    closing_ = false;
    s.push_event(GraspEvent{GraspEvent::Kind::kCaptured, s.now_us, best, best_check, Support::kHeld, -1});
  } else if (open_m < g_.min_grip_m && prev_open_m >= g_.min_grip_m) {
    // Closed on nothing holdable: report the nearest object's reason.
    s.push_event(
        GraspEvent{GraspEvent::Kind::kMissed, s.now_us, best_d < 0.15 ? best : -1, best_check, Support::kTable, -1});
  }
}

namespace {

// Axis-aligned box of an object's turned extents on its support.
void footprint(const ObjectState& x, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
  const Eigen::Vector3d e = x.spec->extents_m();
  const Eigen::Vector3d c = x.pose.apply(x.spec->centre_m());
  const double cs = std::abs(std::cos(x.yaw_rad)), sn = std::abs(std::sin(x.yaw_rad));
  const Eigen::Vector2d half(0.5 * (cs * e.x() + sn * e.y()), 0.5 * (sn * e.x() + cs * e.y()));
  lo = c.head<2>() - half;
  hi = c.head<2>() + half;
}

}  // namespace

void KinematicEngine::release_held(const SimArm& arm, SceneState& s) noexcept {
  if (!s.held) return;
  const std::size_t held = *s.held;
  ObjectState& o = s.objects[held];
  const Pose c = claw(arm);
  const Eigen::Vector3d ext = o.spec->extents_m();
  o.yaw_rad += deg_to_rad(arm.joints().yaw_deg - held_claw_yaw_deg_);
  const Eigen::Vector3d centre = o.pose.apply(o.spec->centre_m());
  GraspEvent e{GraspEvent::Kind::kReleased, s.now_us, static_cast<int>(held), {}, Support::kTable, -1};
  const double half_x = 0.5 * std::max(ext.x(), ext.y());
  if (auto k = shelf_.compartment_at(centre)) {
    // Drops onto that shelf's board at the claw's x (kept inside the side panels).
    o.support = Support::kShelf;
    o.shelf = *k;
    o.pose.t = {std::clamp(c.t.x(), shelf_.x_min_m + half_x, shelf_.x_max_m - half_x),
                std::clamp(centre.y(), shelf_.y_front_m + 0.5 * ext.y(), shelf_.y_back_m - 0.5 * ext.y()),
                shelf_.board_top_z(*k)};
  } else if (centre.x() >= 0.0 && centre.x() <= 0.60 && centre.y() >= 0.0 && centre.y() <= 0.40 && centre.z() > -0.01) {
    o.support = Support::kTable;
    o.shelf = -1;
    o.pose.t = {centre.x(), centre.y(), 0.0};
  } else {
    o.support = Support::kFloor;
    o.shelf = -1;
    o.pose.t = {centre.x(), centre.y(), kFloorZ};
  }
  o.pose.R = rot_z(o.yaw_rad);
  o.on_object = -1;
  if (o.support == Support::kTable || o.support == Support::kShelf) {
    // No interpenetration: rest on the highest top among the objects on the same surface whose
    // footprint overlaps this one's.
    Eigen::Vector2d lo, hi;
    footprint(o, lo, hi);
    double top_z = o.pose.t.z();
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
      const ObjectState& b = s.objects[i];
      if (i == held || b.support != o.support || b.shelf != o.shelf) continue;
      Eigen::Vector2d blo, bhi;
      footprint(b, blo, bhi);
      if (blo.x() >= hi.x() || lo.x() >= bhi.x() || blo.y() >= hi.y() || lo.y() >= bhi.y()) continue;
      const double t = b.pose.t.z() + b.spec->extents_m().z();
      if (t > top_z) {
        top_z = t;
        o.on_object = static_cast<int>(i);
      }
    }
    o.pose.t.z() = top_z;
  }
  e.support = o.support;
  e.shelf = o.shelf;
  e.on_object = o.on_object;
  s.held.reset();
  closing_ = false;
  s.push_event(e);
}

}  // namespace grasp::sim
