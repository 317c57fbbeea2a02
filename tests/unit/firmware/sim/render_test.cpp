#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "grasp/sim/render.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::sim {
namespace {

constexpr std::uint32_t kW = 160, kH = 120;

// A camera at (0.3, -0.5, 0.1) looking along +y (world z up = image up).
CameraModel forward_camera(double hfov_deg = 62.2) {
  Pose p;
  p.R.col(0) = Eigen::Vector3d(1, 0, 0);
  p.R.col(1) = Eigen::Vector3d(0, 0, -1);
  p.R.col(2) = Eigen::Vector3d(0, 1, 0);
  p.t = Eigen::Vector3d(0.3, -0.5, 0.1);
  return CameraModel::from_hfov(p, kW, kH, hfov_deg);
}

DrawItem cube(const Eigen::Vector3d& centre, double size, std::uint16_t id, Rgb c = {200, 40, 40}) {
  DrawItem d;
  d.primitive = Primitive::kBox;
  d.pose.t = centre;
  d.size_m = Eigen::Vector3d::Constant(size);
  d.colour = c;
  d.id = id;
  return d;
}

Lighting no_noise() {
  Lighting l;
  l.noise_sigma = 0.0;
  return l;
}

const GroundTruthBox* find_gt(const std::vector<GroundTruthBox>& gt, std::uint16_t id) {
  for (const auto& g : gt)
    if (g.id == id) return &g;
  return nullptr;
}

TEST(Projection, PinholeMatchesHandComputedPixel) {
  const CameraModel cam = forward_camera();
  // fx = (W/2) / tan(hfov/2) = 80 / tan(31.1 deg) = 132.63 px.
  const double fx = 80.0 / std::tan(31.1 * 3.14159265358979 / 180.0);
  EXPECT_NEAR(cam.fx, fx, 1e-9);
  // World (0.4, 0.5, 0.05) is camera (x = 0.1, y = 0.05 down, z = 1.0).
  Eigen::Vector2d px;
  ASSERT_TRUE(cam.project({0.4, 0.5, 0.05}, px));
  EXPECT_NEAR(px.x(), 80.0 + fx * 0.1, 1e-9);
  EXPECT_NEAR(px.y(), 60.0 + fx * 0.05, 1e-9);
  EXPECT_FALSE(cam.project({0.3, -0.6, 0.1}, px));  // behind the camera
}

TEST(Projection, RenderedCubeLandsWhereProjectionSays) {
  const CameraModel cam = forward_camera();
  const double fx = cam.fx;
  // A 10 cm cube centred 1 m ahead, 10 cm right and 5 cm down of the optical axis; its
  // front face (at 0.95 m) spans 0.10 * fx / 0.95 px.
  std::vector<DrawItem> items = {cube({0.4, 0.5, 0.05}, 0.10, 0)};
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  r.render(items, cam, no_noise(), 1, img, &gt);
  const GroundTruthBox* g = find_gt(gt, 0);
  ASSERT_NE(g, nullptr);
  const double u_front_lo = 80.0 + fx * 0.05 / 0.95, u_front_hi = 80.0 + fx * 0.15 / 0.95;
  const double v_front_lo = 60.0 + fx * 0.0 / 0.95, v_front_hi = 60.0 + fx * 0.10 / 0.95;
  // The silhouette is the front face plus a sliver of the sides seen in perspective.
  EXPECT_NEAR(g->full_box.x_min() * kW, u_front_lo, 1.5);
  EXPECT_NEAR(g->full_box.x_max() * kW, u_front_hi, 1.5);
  EXPECT_NEAR(g->full_box.y_min() * kH, v_front_lo, 1.5);
  EXPECT_NEAR(g->full_box.y_max() * kH, v_front_hi, 1.5);
  EXPECT_EQ(g->visible_px, g->full_px);
  // The pixel at the projected centre of the front face is the cube's.
  const auto u = static_cast<std::uint32_t>(0.5 * (u_front_lo + u_front_hi));
  const auto v = static_cast<std::uint32_t>(0.5 * (v_front_lo + v_front_hi));
  EXPECT_EQ(r.id_buffer()[v * kW + u], 0);
  EXPECT_EQ(r.id_buffer()[5 * kW + 5], DrawItem::kStaticId);
}

TEST(Occlusion, NearerObjectHidesFartherOneInThePixels) {
  const CameraModel cam = forward_camera();
  // Far red cube straight ahead at 1 m, near green cube on the same line at 0.6 m.
  std::vector<DrawItem> items = {cube({0.3, 0.5, 0.1}, 0.10, 0, {200, 30, 30}),
                                 cube({0.3, 0.1, 0.1}, 0.05, 1, {30, 200, 30})};
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  r.render(items, cam, no_noise(), 1, img, &gt);
  const std::uint8_t* centre = img.pixel(kW / 2, kH / 2);
  EXPECT_GT(centre[1], centre[0]);  // green wins at the centre
  EXPECT_EQ(r.id_buffer()[(kH / 2) * kW + kW / 2], 1);
  const GroundTruthBox* far = find_gt(gt, 0);
  ASSERT_NE(far, nullptr);
  // Near cube: 0.05 m at 0.575 m -> ~11.5 px; far cube: 0.1 m at 0.95 m -> ~14 px. The far
  // cube is mostly hidden, and drawing order must not matter.
  EXPECT_LT(far->visible_fraction(), 0.5);
  EXPECT_GT(far->visible_fraction(), 0.0);
  std::swap(items[0], items[1]);
  std::vector<GroundTruthBox> gt2;
  r.render(items, cam, no_noise(), 1, img, &gt2);
  EXPECT_EQ(r.id_buffer()[(kH / 2) * kW + kW / 2], 1);
  EXPECT_EQ(find_gt(gt2, 0)->visible_px, far->visible_px);
}

TEST(Rendering, LambertShadingDependsOnTheLight) {
  const CameraModel cam = forward_camera();
  std::vector<DrawItem> items = {cube({0.3, 0.5, 0.1}, 0.2, 0, {200, 200, 200})};
  Renderer r;
  image::RgbImage img;
  Lighting lit = no_noise();
  lit.to_light = Eigen::Vector3d(0, -1, 0);  // straight at the visible face
  r.render(items, cam, lit, 1, img);
  const int bright = img.pixel(kW / 2, kH / 2)[0];
  lit.to_light = Eigen::Vector3d(0, 0, 1);  // grazing
  r.render(items, cam, lit, 1, img);
  const int dim = img.pixel(kW / 2, kH / 2)[0];
  EXPECT_EQ(dim, static_cast<int>(200 * lit.ambient));
  EXPECT_GT(bright, dim + 50);
}

TEST(Rendering, SensorNoiseIsSeededAndZeroMean) {
  const CameraModel cam = forward_camera();
  std::vector<DrawItem> items;  // background only
  Renderer r;
  image::RgbImage a, b, c;
  Lighting l;
  l.noise_sigma = 4.0;
  r.render(items, cam, l, 42, a);
  r.render(items, cam, l, 42, b);
  r.render(items, cam, l, 43, c);
  EXPECT_EQ(image_hash(a), image_hash(b));
  EXPECT_NE(image_hash(a), image_hash(c));
  double sum = 0, sq = 0;
  for (std::size_t i = 0; i < a.pixels.size(); i += 3) {
    const double d = static_cast<double>(a.pixels[i]) - l.background.r;
    sum += d;
    sq += d * d;
  }
  const double n = static_cast<double>(a.pixels.size()) / 3.0;  // pixels
  EXPECT_NEAR(sum / n, 0.0, 0.3);
  EXPECT_NEAR(std::sqrt(sq / n), 4.0, 0.5);
}

TEST(Rendering, ObjectCrossingTheNearPlaneIsClippedNotDropped) {
  const CameraModel cam = forward_camera();
  // A long box from behind the camera to 0.5 m ahead, below the optical axis.
  DrawItem d = cube({0.3, -0.5, 0.05}, 0.05, 0);
  d.size_m = {0.05, 1.0, 0.02};
  std::vector<DrawItem> items = {d};
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  r.render(items, cam, no_noise(), 1, img, &gt);
  const GroundTruthBox* g = find_gt(gt, 0);
  ASSERT_NE(g, nullptr);
  EXPECT_GT(g->visible_px, 100u);
  EXPECT_NEAR(g->full_box.y_max(), 1.0, 1e-9);  // runs off the bottom of the image
}

TEST(WorldRender, ShelfLayoutBandsAreOrderedTopToBottom) {
  Scenario sc;
  auto w = World::create(WorldConfig{}, sc);
  ASSERT_TRUE(w.ok());
  const WorkspaceLayout lay = w->workspace_layout();
  ASSERT_EQ(lay.shelves.size(), 3u);
  EXPECT_EQ(lay.shelves[0].name, "top");
  EXPECT_EQ(lay.shelves[2].name, "bottom");
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_LT(lay.shelves[k].y_min, lay.shelves[k].y_max);
    if (k > 0) {
      EXPECT_LE(lay.shelves[k - 1].y_max, lay.shelves[k].y_min);
    }
  }
  EXPECT_LT(lay.x_min, 0.5);
  EXPECT_GT(lay.x_max, 0.5);
}

TEST(WorldRender, ObjectOnTheTableProjectsWhereTheEffectorCameraPointsAtIt) {
  WorldConfig cfg;
  cfg.effector = {kW, kH, 62.2};
  Scenario sc;
  sc.objects = {{"blue block", 0.30, 0.20, 0.0}};
  // Jaw midpoint on the block's centre (grasp distance), 45 deg approach.
  const ArmGeometry& g = cfg.arm.geometry;
  const Eigen::Vector3d centre(0.30, 0.20, 0.0225);
  sc.arm_start = pose_for_claw(g, centre, 0.0, 45.0, 0.0, 0.0);
  auto w = World::create(cfg, sc);
  ASSERT_TRUE(w.ok());
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  w->render(CameraId::kEffector, r, img, &gt);
  const GroundTruthBox* b = find_gt(gt, 0);
  ASSERT_NE(b, nullptr);
  // The camera axis passes through the jaw midpoint, so a block between the jaws is centred
  // in the image -- what the paper's controller drives toward. (The box is the silhouette's,
  // which includes the top face seen from above, so its centre sits a little high.)
  EXPECT_NEAR(b->visible_box.cx, 0.5, 0.02);
  EXPECT_NEAR(b->visible_box.cy, 0.5, 0.05);
  EXPECT_GT(b->visible_box.w, 0.3);  // 4.5 cm at ~7.3 cm from the lens
  EXPECT_GT(b->visible_fraction(), 0.99);
}

// The sim's determinism promise across machines: the same seed gives the same bytes on x86-64
// and on aarch64 (the Pi), where this test runs under qemu in `./grasp test`. The hashes were
// recorded on x86-64; before the fixes, aarch64 differed in every frame, first because the
// sorting scene's layout drew x and y in the opposite order (scenario.cpp), then by 10-30 pixels
// per frame because Eigen's NEON products fuse multiply-adds (render.cpp). A deliberate change to
// the renderer, the world or the scenarios changes these hashes: record the new ones from either
// machine, and check that the other one agrees.
TEST(CrossArchitecture, SortingSceneFramesAreTheSameBytesOnEveryMachine) {
  auto sc = sorting_scenario(1);
  ASSERT_TRUE(sc.ok());
  auto w = World::create(WorldConfig{}, *sc);  // the daemon's 640x480 cameras, wood table
  ASSERT_TRUE(w.ok());
  Renderer r;
  image::RgbImage img;
  struct View {
    double x_m, y_m, yaw_deg;
    std::uint64_t hash;
  };
  // Sorting search stations (experiments' sort_search_stations), as the demo's daemon renders them.
  const View views[] = {{0.30, 0.10, -40.0, 0xe400d144539adddeULL},
                        {0.16, 0.10, 40.0, 0x0db40d86455d804cULL},
                        {0.38, 0.20, 0.0, 0x5a21079ad52d711eULL}};
  for (const View& v : views) {
    JointState q;
    q.gantry_x_m = v.x_m;
    q.gantry_y_m = v.y_m;
    q.gantry_z_m = 0.30;
    q.pitch_deg = 55.0;
    q.yaw_deg = v.yaw_deg;
    w->reset_arm(q);
    w->render(CameraId::kEffector, r, img);
    char got[32];
    std::snprintf(got, sizeof got, "0x%016llxULL", static_cast<unsigned long long>(image_hash(img)));
    EXPECT_EQ(image_hash(img), v.hash) << "effector view at x=" << v.x_m << " y=" << v.y_m << " yaw=" << v.yaw_deg
                                       << ": hash " << got;
  }
  w->render(CameraId::kShelf, r, img);
  char got[32];
  std::snprintf(got, sizeof got, "0x%016llxULL", static_cast<unsigned long long>(image_hash(img)));
  EXPECT_EQ(image_hash(img), 0x373d13c295fb8973ULL) << "shelf view: hash " << got;
}

}  // namespace
}  // namespace grasp::sim
