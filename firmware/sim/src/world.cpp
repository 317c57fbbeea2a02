#include "grasp/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "grasp/sim/rng.hpp"

namespace grasp::sim {

namespace {

constexpr std::size_t kMaxEvents = 4096;
constexpr Rgb kShelfColour{226, 220, 206};
constexpr Rgb kShelfBackColour{206, 198, 184};
constexpr Rgb kFloorColour{110, 112, 118};
constexpr Rgb kArmColour{70, 72, 78};
constexpr Rgb kJawColour{40, 40, 44};
constexpr double kFloorZ = -0.75;

DrawItem scenery_box(double x0, double x1, double y0, double y1, double z0, double z1, Rgb c,
                     Texture t = Texture::kPlain) {
  DrawItem d;
  d.primitive = Primitive::kBox;
  d.pose.t = {0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)};
  d.size_m = {x1 - x0, y1 - y0, z1 - z0};
  d.colour = c;
  d.texture = t;
  return d;
}

std::uint64_t mix64(std::uint64_t h, std::uint64_t v) noexcept {
  h ^= v + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
  h *= 0xBF58476D1CE4E5B9ULL;
  return h ^ (h >> 31);
}

std::uint64_t bits(double d) noexcept {
  std::uint64_t u = 0;
  std::memcpy(&u, &d, sizeof u);
  return u;
}

}  // namespace

std::string_view to_string(Support s) noexcept {
  switch (s) {
    case Support::kTable:
      return "table";
    case Support::kShelf:
      return "shelf";
    case Support::kHeld:
      return "held";
    case Support::kFloor:
      return "floor";
  }
  return "?";
}

Status ShelfGeometry::validate() const {
  if (count < 1 || count > 8) return make_error(ErrorCode::kInvalidArgument, "shelf.count: must be in [1, 8]");
  if (!(x_max_m > x_min_m + 0.1))
    return make_error(ErrorCode::kInvalidArgument, "shelf.x_min_m/x_max_m: need at least 0.1 m width");
  if (!(y_back_m > y_front_m + 0.05))
    return make_error(ErrorCode::kInvalidArgument, "shelf.y_front_m/y_back_m: need at least 0.05 m depth");
  if (!(spacing_m > board_thickness_m + 0.03))
    return make_error(ErrorCode::kInvalidArgument, "shelf.spacing_m: must exceed board_thickness_m + 0.03 m");
  if (!(board_thickness_m > 0.0))
    return make_error(ErrorCode::kInvalidArgument, "shelf.board_thickness_m: must be > 0");
  return {};
}

Status WorldConfig::validate() const {
  if (auto s = arm.validate(); !s) return make_error(ErrorCode::kInvalidArgument, "arm." + s.error().message);
  if (auto s = shelf.validate(); !s) return s;
  for (const auto* c : {&effector, &shelf_camera}) {
    const char* which = c == &effector ? "effector" : "shelf_camera";
    if (c->width < 16 || c->height < 16 || c->width > 4096 || c->height > 4096)
      return make_error(ErrorCode::kInvalidArgument, std::string(which) + ".width/height: must be in [16, 4096]");
    if (!(c->hfov_deg > 1.0 && c->hfov_deg < 170.0))
      return make_error(ErrorCode::kInvalidArgument, std::string(which) + ".hfov_deg: must be in (1, 170)");
  }
  if ((shelf_camera_target_m - shelf_camera_eye_m).norm() < 0.05)
    return make_error(ErrorCode::kInvalidArgument, "shelf_camera_target_m: must be at least 5 cm from the eye");
  if (max_substep_us < 100 || max_substep_us > 100000)
    return make_error(ErrorCode::kInvalidArgument, "max_substep_us: must be in [100, 100000]");
  if (!(lighting_variation >= 0.0 && lighting_variation <= 2.0))
    return make_error(ErrorCode::kInvalidArgument, "lighting_variation: must be in [0, 2]");
  return {};
}

Result<World> World::create(const WorldConfig& cfg, const Scenario& scenario) {
  if (auto s = cfg.validate(); !s) return s.error();
  auto arm = SimArm::create(cfg.arm);
  if (!arm) return arm.error();
  World w;
  w.cfg_ = cfg;
  w.scenario_ = scenario;
  w.arm_ = std::move(*arm);
  w.arm_.reset(scenario.arm_start);

  // Per-run lighting, from the seed: light direction, ambient/diffuse balance, colour temperature.
  Rng rng = Rng(scenario.seed).fork(0x4C49474854ULL);  // "LIGHT"
  const double v = cfg.lighting_variation;
  w.lighting_ = cfg.lighting;
  const double az =
      deg_to_rad(rng.uniform(-35.0, 35.0) * v) + std::atan2(cfg.lighting.to_light.y(), cfg.lighting.to_light.x());
  const Eigen::Vector3d base = cfg.lighting.to_light.normalized();
  const double el = std::asin(std::clamp(base.z(), -1.0, 1.0)) + deg_to_rad(rng.uniform(-12.0, 12.0) * v);
  w.lighting_.to_light =
      Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)).normalized();
  w.lighting_.ambient = std::max(0.05, cfg.lighting.ambient * (1.0 + rng.uniform(-0.15, 0.15) * v));
  w.lighting_.diffuse = std::max(0.05, cfg.lighting.diffuse * (1.0 + rng.uniform(-0.15, 0.15) * v));
  const double warm = rng.uniform(-0.06, 0.06) * v;  // + = warmer (tungsten), - = cooler (daylight)
  w.lighting_.tint = cfg.lighting.tint.cwiseProduct(Eigen::Vector3d(1.0 + warm, 1.0, 1.0 - warm));

  for (std::size_t i = 0; i < scenario.objects.size(); ++i) {
    const ObjectPlacement& p = scenario.objects[i];
    auto idx = find_object(p.name);
    if (!idx)
      return make_error(ErrorCode::kNotFound, "scenario.objects[" + std::to_string(i) + "]: " + idx.error().message);
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_deg))
      return make_error(ErrorCode::kInvalidArgument, "scenario.objects[" + std::to_string(i) + "]: non-finite pose");
    ObjectState o;
    o.catalogue_index = *idx;
    o.spec = &catalogue()[*idx];
    o.yaw_rad = deg_to_rad(p.yaw_deg);
    o.pose.t = {p.x_m, p.y_m, 0.0};
    o.pose.R = rot_z(o.yaw_rad);
    w.objects_.push_back(o);
  }
  if (w.objects_.size() >= DrawItem::kStaticId)
    return make_error(ErrorCode::kTooLarge, "scenario.objects: at most 65534 objects");

  // Static scenery: floor, table, shelf unit on a cabinet.
  const ShelfGeometry& s = cfg.shelf;
  w.scenery_.push_back(scenery_box(0.0, 0.60, 0.0, 0.40, -0.03, 0.0, cfg.table_colour, cfg.table_texture));
  const double t = s.board_thickness_m;
  w.scenery_.push_back(
      scenery_box(s.x_min_m, s.x_max_m, s.y_front_m, s.y_back_m, kFloorZ, s.bottom_z_m - t, kShelfBackColour));
  for (int k = 0; k < s.count; ++k) {
    const double top = s.board_top_z(k);
    w.scenery_.push_back(scenery_box(s.x_min_m, s.x_max_m, s.y_front_m, s.y_back_m, top - t, top, kShelfColour));
  }
  w.scenery_.push_back(
      scenery_box(s.x_min_m, s.x_max_m, s.y_front_m, s.y_back_m, s.roof_z(), s.roof_z() + t, kShelfColour));
  w.scenery_.push_back(
      scenery_box(s.x_min_m - t, s.x_min_m, s.y_front_m, s.y_back_m, s.bottom_z_m - t, s.roof_z() + t, kShelfColour));
  w.scenery_.push_back(
      scenery_box(s.x_max_m, s.x_max_m + t, s.y_front_m, s.y_back_m, s.bottom_z_m - t, s.roof_z() + t, kShelfColour));
  w.scenery_.push_back(
      scenery_box(s.x_min_m, s.x_max_m, s.y_back_m, s.y_back_m + t, s.bottom_z_m, s.roof_z(), kShelfBackColour));
  w.scenery_.push_back(scenery_box(-1.5, 2.1, -1.5, 1.3, kFloorZ - 0.02, kFloorZ, kFloorColour));
  return w;
}

double World::jaw_opening_m() const noexcept {
  const double open = cfg_.arm.geometry.opening_m(arm_.joints().claw);
  return held_ ? std::max(open, held_width_m_) : open;
}

std::optional<std::size_t> World::find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i].spec->name == name) return i;
  return std::nullopt;
}

void World::step(std::int64_t dt_us) noexcept {
  if (dt_us <= 0) return;
  std::int64_t left = dt_us;
  while (left > 0) {
    const std::int64_t h = std::min(left, cfg_.max_substep_us);
    substep(static_cast<double>(h) * 1e-6);
    now_us_ += h;
    left -= h;
  }
}

void World::substep(double dt_s) noexcept {
  const double prev_open = cfg_.arm.geometry.opening_m(arm_.joints().claw);
  arm_.step(dt_s);
  const double open = cfg_.arm.geometry.opening_m(arm_.joints().claw);
  update_grasp(prev_open, open);
  if (held_) objects_[*held_].pose = claw() * held_relative_;
}

void World::update_grasp(double prev_open_m, double open_m) noexcept {
  const ArmGeometry& g = cfg_.arm.geometry;
  auto push_event = [this](const GraspEvent& e) {
    if (events_.size() >= kMaxEvents) events_.erase(events_.begin());
    events_.push_back(e);
  };
  if (held_) {
    if (open_m > held_width_m_ + 0.002) release_held();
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
  const Pose c = claw();
  int best = -1;
  double best_d = 1e9;
  CaptureCheck best_check;
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const ObjectState& o = objects_[i];
    if (o.support == Support::kHeld || o.support == Support::kFloor) continue;
    const CaptureCheck chk = check_capture(g, c, *o.spec, o.pose, closing_start_open_m_);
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
    held_ = static_cast<std::size_t>(best);
    ObjectState& o = objects_[*held_];
    held_relative_ = c.inverse() * o.pose;
    held_width_m_ = best_check.width_m;
    held_claw_yaw_deg_ = arm_.joints().yaw_deg;
    o.support = Support::kHeld;
    o.shelf = -1;
    closing_ = false;
    push_event(GraspEvent{GraspEvent::Kind::kCaptured, now_us_, best, best_check, Support::kHeld, -1});
  } else if (open_m < g.min_grip_m && prev_open_m >= g.min_grip_m) {
    // Closed on nothing holdable: report the nearest object's reason.
    push_event(
        GraspEvent{GraspEvent::Kind::kMissed, now_us_, best_d < 0.15 ? best : -1, best_check, Support::kTable, -1});
  }
}

std::optional<int> World::shelf_at(const Eigen::Vector3d& p) const noexcept {
  const ShelfGeometry& s = cfg_.shelf;
  if (p.x() < s.x_min_m || p.x() > s.x_max_m || p.y() < s.y_front_m - 0.02 || p.y() > s.y_back_m) return std::nullopt;
  for (int k = 0; k < s.count; ++k) {
    const double lo = s.board_top_z(k);
    const double hi = k == 0 ? s.roof_z() : s.board_top_z(k - 1) - s.board_thickness_m;
    if (p.z() >= lo && p.z() < hi) return k;
  }
  return std::nullopt;
}

void World::release_held() noexcept {
  if (!held_) return;
  ObjectState& o = objects_[*held_];
  const ShelfGeometry& s = cfg_.shelf;
  const Pose c = claw();
  const Eigen::Vector3d ext = o.spec->extents_m();
  o.yaw_rad += deg_to_rad(arm_.joints().yaw_deg - held_claw_yaw_deg_);
  const Eigen::Vector3d centre = o.pose.apply(o.spec->centre_m());
  GraspEvent e{GraspEvent::Kind::kReleased, now_us_, static_cast<int>(*held_), {}, Support::kTable, -1};
  const double half_x = 0.5 * std::max(ext.x(), ext.y());
  if (auto k = shelf_at(centre)) {
    // Drops onto that shelf's board at the claw's x (kept inside the side panels).
    o.support = Support::kShelf;
    o.shelf = *k;
    o.pose.t = {std::clamp(c.t.x(), s.x_min_m + half_x, s.x_max_m - half_x),
                std::clamp(centre.y(), s.y_front_m + 0.5 * ext.y(), s.y_back_m - 0.5 * ext.y()), s.board_top_z(*k)};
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
    // footprint (axis-aligned box of the turned extents) overlaps this one's.
    auto footprint = [](const ObjectState& x, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
      const Eigen::Vector3d e = x.spec->extents_m();
      const Eigen::Vector3d c = x.pose.apply(x.spec->centre_m());
      const double cs = std::abs(std::cos(x.yaw_rad)), sn = std::abs(std::sin(x.yaw_rad));
      const Eigen::Vector2d half(0.5 * (cs * e.x() + sn * e.y()), 0.5 * (sn * e.x() + cs * e.y()));
      lo = c.head<2>() - half;
      hi = c.head<2>() + half;
    };
    Eigen::Vector2d lo, hi;
    footprint(o, lo, hi);
    double top_z = o.pose.t.z();
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      const ObjectState& b = objects_[i];
      if (i == *held_ || b.support != o.support || b.shelf != o.shelf) continue;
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
  held_.reset();
  closing_ = false;
  if (events_.size() >= kMaxEvents) events_.erase(events_.begin());
  events_.push_back(e);
}

CameraModel World::camera(CameraId id) const {
  if (id == CameraId::kEffector) {
    const Pose p = effector_camera_pose(cfg_.arm.geometry, arm_.joints());
    return CameraModel::from_hfov(p, cfg_.effector.width, cfg_.effector.height, cfg_.effector.hfov_deg);
  }
  const Pose p = CameraModel::look_at(cfg_.shelf_camera_eye_m, cfg_.shelf_camera_target_m);
  return CameraModel::from_hfov(p, cfg_.shelf_camera.width, cfg_.shelf_camera.height, cfg_.shelf_camera.hfov_deg);
}

void World::draw_list(CameraId id, std::vector<DrawItem>& items) const {
  // Nearest things first (objects, arm, then the big scenery quads), so the z-test rejects
  // hidden table and floor pixels before they are shaded.
  items.clear();
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const ObjectState& o = objects_[i];
    for (const Part& part : o.spec->parts) {
      DrawItem d;
      d.primitive = part.primitive;
      d.pose = o.pose * Pose{rpy_matrix(part.rpy_rad), part.offset_m};
      d.size_m = part.size_m;
      d.colour = part.colour;
      d.texture = part.texture;
      d.id = static_cast<std::uint16_t>(i);
      items.push_back(d);
    }
  }
  if (id == CameraId::kShelf) {
    // The claw as the shelf camera sees it: a wrist block and two jaws.
    const ArmGeometry& g = cfg_.arm.geometry;
    const JointState q = arm_.joints();
    const Pose c = claw_pose(g, q);
    const Pose pivot{c.R, c.t - c.R * Eigen::Vector3d(0, g.wrist_to_jaw_m, 0)};
    DrawItem wrist;
    wrist.pose = pivot * Pose{Eigen::Matrix3d::Identity(),
                              Eigen::Vector3d(0, 0.5 * (g.wrist_to_jaw_m - 0.5 * g.jaw_length_m), 0)};
    wrist.size_m = {0.05, g.wrist_to_jaw_m - 0.5 * g.jaw_length_m, 0.04};
    wrist.colour = kArmColour;
    items.push_back(wrist);
    const double half_gap = 0.5 * jaw_opening_m();
    for (double side : {-1.0, 1.0}) {
      DrawItem jaw;
      jaw.pose = c * Pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(side * (half_gap + 0.004), 0, 0)};
      jaw.size_m = {0.008, g.jaw_length_m, g.jaw_thickness_m};
      jaw.colour = kJawColour;
      items.push_back(jaw);
    }
  }
  items.insert(items.end(), scenery_.begin(), scenery_.end());
}
std::uint64_t World::frame_seed(CameraId id) const noexcept {
  std::uint64_t h = mix64(scenario_.seed, 0x4E4F495345ULL);  // "NOISE"
  h = mix64(h, static_cast<std::uint64_t>(id));
  return mix64(h, static_cast<std::uint64_t>(now_us_));
}

RenderStats World::render(CameraId id, Renderer& renderer, image::RgbImage& out,
                          std::vector<GroundTruthBox>* gt) const {
  thread_local std::vector<DrawItem> items;
  draw_list(id, items);
  return renderer.render(items, camera(id), lighting_, frame_seed(id), out, gt);
}

std::vector<std::pair<std::string, Box>> World::placed_boxes(Renderer& renderer) const {
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  render(CameraId::kShelf, renderer, img, &gt);
  std::vector<std::pair<std::string, Box>> out;
  for (const GroundTruthBox& g : gt) {
    if (g.id < objects_.size() && objects_[g.id].support == Support::kShelf && g.visible_px > 0)
      out.emplace_back(objects_[g.id].spec->name, g.visible_box);
  }
  return out;
}

WorkspaceLayout World::workspace_layout() const {
  const CameraModel cam = camera(CameraId::kShelf);
  const ShelfGeometry& s = cfg_.shelf;
  auto norm = [&cam](const Eigen::Vector3d& p) {
    Eigen::Vector2d px(0, 0);
    cam.project(p, px);
    return Eigen::Vector2d(px.x() / cam.width, px.y() / cam.height);
  };
  WorkspaceLayout layout;
  const double xm = 0.5 * (s.x_min_m + s.x_max_m);
  layout.x_min = std::clamp(norm({s.x_min_m, s.y_front_m, s.bottom_z_m}).x(), 0.0, 1.0);
  layout.x_max = std::clamp(norm({s.x_max_m, s.y_front_m, s.bottom_z_m}).x(), 0.0, 1.0);
  for (int k = 0; k < s.count; ++k) {
    ShelfBand b;
    if (s.count == 3)
      b.name = k == 0 ? "top" : k == 1 ? "middle" : "bottom";
    else if (k == 0)
      b.name = "top";
    else if (k == s.count - 1)
      b.name = "bottom";
    else
      b.name = "shelf " + std::to_string(k + 1);
    const double lo = s.board_top_z(k);
    const double hi = k == 0 ? s.roof_z() : s.board_top_z(k - 1) - s.board_thickness_m;
    b.y_min = std::clamp(norm({xm, s.y_front_m, hi}).y(), 0.0, 1.0);
    b.y_max = std::clamp(norm({xm, s.y_front_m, lo}).y(), 0.0, 1.0);
    layout.shelves.push_back(b);
  }
  return layout;
}

void World::reset_arm(const JointState& q) noexcept {
  arm_.reset(q);
  closing_ = false;
  if (held_) objects_[*held_].pose = claw() * held_relative_;
}

Status World::place_object(std::size_t index, double x_m, double y_m, double yaw_deg) {
  if (index >= objects_.size())
    return make_error(ErrorCode::kInvalidArgument, "place_object: index " + std::to_string(index) + " out of range");
  if (held_ && *held_ == index) held_.reset();
  ObjectState& o = objects_[index];
  o.yaw_rad = deg_to_rad(yaw_deg);
  o.support = Support::kTable;
  o.shelf = -1;
  o.on_object = -1;
  o.pose.R = rot_z(o.yaw_rad);
  o.pose.t = {x_m, y_m, 0.0};
  return {};
}

std::uint64_t World::state_hash() const noexcept {
  std::uint64_t h = mix64(0, static_cast<std::uint64_t>(now_us_));
  for (std::size_t i = 0; i < arm_.channel_count(); ++i) {
    h = mix64(h, bits(arm_.servo(i).motor()));
    h = mix64(h, bits(arm_.servo(i).output()));
  }
  for (const ObjectState& o : objects_) {
    for (int k = 0; k < 3; ++k) h = mix64(h, bits(o.pose.t[k]));
    for (int k = 0; k < 9; ++k) h = mix64(h, bits(o.pose.R.data()[k]));
    h = mix64(h, static_cast<std::uint64_t>(o.support));
    h = mix64(h, static_cast<std::uint64_t>(o.on_object) + 1);
  }
  return h;
}

}  // namespace grasp::sim
