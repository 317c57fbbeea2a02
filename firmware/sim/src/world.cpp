#include "grasp/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "engine/kinematic_engine.hpp"
#include "engine/mujoco_engine.hpp"
#include "grasp/sim/rng.hpp"

namespace grasp::sim {

namespace {

constexpr Rgb kShelfColour{226, 220, 206};
constexpr Rgb kShelfBackColour{206, 198, 184};
constexpr Rgb kFloorColour{110, 112, 118};
constexpr Rgb kArmColour{70, 72, 78};
constexpr Rgb kJawColour{40, 40, 44};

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
  if (physics == Physics::kMujoco) {
    if (auto s = mujoco.validate(); !s) return make_error(ErrorCode::kInvalidArgument, "mujoco." + s.error().message);
  }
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
    w.scene_.objects.push_back(o);
  }
  if (w.scene_.objects.size() >= DrawItem::kStaticId)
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
  if (cfg.physics == Physics::kMujoco) {
    auto engine = make_mujoco_engine(cfg, w.arm_, w.scene_);
    if (!engine) return engine.error();
    w.engine_ = std::move(*engine);
  } else {
    w.engine_ = std::make_unique<KinematicEngine>(cfg.arm.geometry, cfg.shelf);
  }
  return w;
}

double World::jaw_opening_m() const noexcept { return engine_->jaw_opening_m(arm_, scene_); }

std::optional<std::size_t> World::find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < scene_.objects.size(); ++i)
    if (scene_.objects[i].spec->name == name) return i;
  return std::nullopt;
}

void World::step(std::int64_t dt_us) noexcept {
  if (dt_us <= 0) return;
  std::int64_t left = dt_us;
  while (left > 0) {
    const std::int64_t h = std::min(left, cfg_.max_substep_us);
    substep(static_cast<double>(h) * 1e-6);
    scene_.now_us += h;
    left -= h;
  }
}

void World::substep(double dt_s) noexcept {
  const double prev_open = cfg_.arm.geometry.opening_m(arm_.joints().claw);
  arm_.step(dt_s);
  engine_->substep(arm_, prev_open, dt_s, scene_);
}

std::optional<int> World::shelf_at(const Eigen::Vector3d& p) const noexcept { return cfg_.shelf.compartment_at(p); }

CameraModel World::camera(CameraId id) const {
  if (id == CameraId::kEffector) {
    const Pose p = effector_camera_pose(cfg_.arm.geometry, claw());
    return CameraModel::from_hfov(p, cfg_.effector.width, cfg_.effector.height, cfg_.effector.hfov_deg);
  }
  const Pose p = CameraModel::look_at(cfg_.shelf_camera_eye_m, cfg_.shelf_camera_target_m);
  return CameraModel::from_hfov(p, cfg_.shelf_camera.width, cfg_.shelf_camera.height, cfg_.shelf_camera.hfov_deg);
}

void World::draw_list(CameraId id, std::vector<DrawItem>& items) const {
  // Nearest things first (objects, arm, then the big scenery quads), so the z-test rejects
  // hidden table and floor pixels before they are shaded.
  items.clear();
  for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
    const ObjectState& o = scene_.objects[i];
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
    const Pose c = claw();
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
  return mix64(h, static_cast<std::uint64_t>(scene_.now_us));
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
    if (g.id < scene_.objects.size() && scene_.objects[g.id].support == Support::kShelf && g.visible_px > 0)
      out.emplace_back(scene_.objects[g.id].spec->name, g.visible_box);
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
  engine_->reset_arm(arm_, scene_);
}

Status World::place_object(std::size_t index, double x_m, double y_m, double yaw_deg) {
  if (index >= scene_.objects.size())
    return make_error(ErrorCode::kInvalidArgument, "place_object: index " + std::to_string(index) + " out of range");
  if (scene_.held && *scene_.held == index) scene_.held.reset();
  ObjectState& o = scene_.objects[index];
  o.yaw_rad = deg_to_rad(yaw_deg);
  o.support = Support::kTable;
  o.shelf = -1;
  o.on_object = -1;
  o.pose.R = rot_z(o.yaw_rad);
  o.pose.t = {x_m, y_m, 0.0};
  engine_->place_object(index, scene_);
  return {};
}

Status World::place_object_at(std::size_t index, const Pose& pose) {
  if (index >= scene_.objects.size())
    return make_error(ErrorCode::kInvalidArgument, "place_object_at: index " + std::to_string(index) + " out of range");
  if (scene_.held && *scene_.held == index) scene_.held.reset();
  ObjectState& o = scene_.objects[index];
  o.pose = pose;
  o.yaw_rad = std::atan2(pose.R(1, 0), pose.R(0, 0));
  o.on_object = -1;
  const auto k = cfg_.shelf.compartment_at(pose.apply(o.spec->centre_m()));
  o.support = k ? Support::kShelf : Support::kTable;
  o.shelf = k ? *k : -1;
  engine_->place_object(index, scene_);
  return {};
}

std::uint64_t World::state_hash() const noexcept {
  std::uint64_t h = mix64(0, static_cast<std::uint64_t>(scene_.now_us));
  for (std::size_t i = 0; i < arm_.channel_count(); ++i) {
    h = mix64(h, bits(arm_.servo(i).motor()));
    h = mix64(h, bits(arm_.servo(i).output()));
  }
  for (const ObjectState& o : scene_.objects) {
    for (int k = 0; k < 3; ++k) h = mix64(h, bits(o.pose.t[k]));
    for (int k = 0; k < 9; ++k) h = mix64(h, bits(o.pose.R.data()[k]));
    h = mix64(h, static_cast<std::uint64_t>(o.support));
    h = mix64(h, static_cast<std::uint64_t>(o.on_object) + 1);
  }
  return h;
}

}  // namespace grasp::sim
