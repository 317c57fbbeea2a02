// Golden digests of Renderer::render for fixed scenes: every output of a render (the frame's
// bytes, the id buffer, the ground-truth boxes and the stats) is folded into one 64-bit value and
// compared against the value recorded from the renderer as it is. A restructuring of the renderer
// must keep these exactly; a deliberate change to what it draws changes them, and then the new
// values are recorded (the failure message prints them) and checked on the other architecture.
// The scenes cover each primitive and texture, occlusion, near-plane clipping, back faces, both
// noise sigmas (the noise table is rebuilt when sigma changes), frame-size changes on one renderer
// and the silhouette-stamp wrap.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "grasp/sim/render.hpp"

namespace grasp::sim {
namespace {

class Digest {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  template <typename T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
  [[nodiscard]] std::uint64_t get() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

void add_box(Digest& d, const Box& b) {
  d.value(b.cx);
  d.value(b.cy);
  d.value(b.w);
  d.value(b.h);
}

// One render's every output in one value.
std::uint64_t render_digest(Renderer& r, const std::vector<DrawItem>& items, const CameraModel& cam,
                            const Lighting& light, std::uint64_t seed, bool with_gt) {
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  const RenderStats stats = r.render(items, cam, light, seed, img, with_gt ? &gt : nullptr);
  Digest d;
  d.value(image_hash(img));
  const auto ids = r.id_buffer();
  d.bytes(ids.data(), ids.size_bytes());
  d.value(stats.triangles_drawn);
  d.value(stats.pixels_shaded);
  d.value(gt.size());
  for (const GroundTruthBox& g : gt) {
    d.value(g.id);
    d.value(g.visible_px);
    d.value(g.full_px);
    add_box(d, g.visible_box);
    add_box(d, g.full_box);
  }
  return d.get();
}

std::string hex(std::uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%016llxULL", static_cast<unsigned long long>(v));
  return buf;
}

DrawItem part(Primitive prim, const Eigen::Vector3d& centre, const Eigen::Vector3d& size, double yaw_deg, Rgb colour,
              Texture texture, std::uint16_t id) {
  DrawItem d;
  d.primitive = prim;
  d.pose.t = centre;
  const double a = deg_to_rad(yaw_deg);
  d.pose.R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  d.size_m = size;
  d.colour = colour;
  d.texture = texture;
  d.id = id;
  return d;
}

// A table top with a wood grain, and on it a textured box, a cylinder, a sphere and a box that
// the cylinder partly hides; a wall behind as scenery.
std::vector<DrawItem> table_scene() {
  return {
      part(Primitive::kBox, {0.3, 0.4, -0.01}, {0.8, 0.6, 0.02}, 0, {150, 110, 70}, Texture::kWoodGrain,
           DrawItem::kStaticId),
      part(Primitive::kBox, {0.3, 0.75, 0.2}, {0.9, 0.02, 0.5}, 0, {190, 190, 180}, Texture::kPlain,
           DrawItem::kStaticId),
      part(Primitive::kBox, {0.18, 0.35, 0.03}, {0.05, 0.05, 0.06}, 25, {200, 40, 40}, Texture::kBubbles, 0),
      part(Primitive::kCylinder, {0.32, 0.30, 0.04}, {0.06, 0.06, 0.08}, 0, {40, 160, 60}, Texture::kBrushedMetal, 1),
      part(Primitive::kSphere, {0.44, 0.38, 0.025}, {0.05, 0.05, 0.05}, 0, {40, 60, 200}, Texture::kPlain, 2),
      part(Primitive::kBox, {0.34, 0.42, 0.03}, {0.07, 0.04, 0.06}, -15, {220, 200, 40}, Texture::kWoodGrain, 4),
  };
}

CameraModel camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, std::uint32_t w, std::uint32_t h,
                   double hfov_deg = 62.2) {
  return CameraModel::from_hfov(CameraModel::look_at(eye, target), w, h, hfov_deg);
}

Lighting light_with(double sigma) {
  Lighting l;
  l.noise_sigma = sigma;
  return l;
}

struct Shot {
  const char* name;
  Eigen::Vector3d eye;
  Eigen::Vector3d target;
  std::uint32_t w, h;
  double sigma;
  std::uint64_t seed;
  bool with_gt;
  std::uint64_t expected;
};

TEST(RenderGolden, FixedScenesRenderTheRecordedBytesBoxesAndStats) {
  // One renderer for all shots, in this order, so buffer reuse across sizes and the noise
  // table's rebuild on a sigma change are part of what is checked.
  const Shot shots[] = {
      {"small first frame", {0.30, -0.20, 0.35}, {0.30, 0.40, 0.0}, 96, 72, 0.0, 1, true, 0xc35d0ce60b1ceb7fULL},
      {"overview, buffers grow", {0.30, -0.20, 0.35}, {0.30, 0.40, 0.0}, 160, 120, 0.0, 1, true, 0xad3a5cc382a3a2feULL},
      {"low oblique, noise 3", {0.05, 0.10, 0.08}, {0.35, 0.40, 0.03}, 160, 120, 3.0, 7, true, 0xaeab0d4693218a11ULL},
      {"same, noise 6", {0.05, 0.10, 0.08}, {0.35, 0.40, 0.03}, 160, 120, 6.0, 7, true, 0x382ac87d90edb1b8ULL},
      {"front, no gt", {0.30, 0.05, 0.20}, {0.30, 0.40, 0.02}, 160, 120, 3.0, 99, false, 0xdefcafa44cdda94dULL},
      {"smaller, reused buffers", {0.50, 0.10, 0.15}, {0.30, 0.38, 0.03}, 96, 72, 0.0, 3, true, 0xb719583d4b38b2fcULL},
      {"close-up, near clip", {0.30, 0.27, 0.05}, {0.32, 0.30, 0.04}, 160, 120, 3.0, 5, true, 0x724a7a97745ec432ULL},
      {"inside a cylinder", {0.32, 0.30, 0.04}, {0.32, 0.60, 0.04}, 160, 120, 0.0, 2, true, 0xb844a9fb8fc6e6bbULL},
      {"from above, wide", {0.30, 0.38, 0.60}, {0.30, 0.40, 0.0}, 160, 120, 3.0, 11, true, 0x4178ad98d9689b85ULL},
  };
  Renderer r;
  const std::vector<DrawItem> items = table_scene();
  for (const Shot& s : shots) {
    const CameraModel cam = camera(s.eye, s.target, s.w, s.h);
    const std::uint64_t got = render_digest(r, items, cam, light_with(s.sigma), s.seed, s.with_gt);
    EXPECT_EQ(got, s.expected) << s.name << ": digest " << hex(got);
  }
}

TEST(RenderGolden, SilhouetteStampsStayExactAcrossTheirWrap) {
  // The stamp counter wraps every 65536 frames; the frame after the wrap must still report the
  // same silhouettes as a fresh renderer does. The two objects do not overlap in the image, so a
  // stale stamp of one is not overwritten by the other's.
  const std::vector<DrawItem> items = {
      part(Primitive::kBox, {-0.12, 0.5, 0.0}, {0.2, 0.2, 0.2}, 30, {200, 40, 40}, Texture::kPlain, 0),
      part(Primitive::kBox, {0.15, 0.6, 0.0}, {0.2, 0.2, 0.2}, 0, {40, 40, 200}, Texture::kPlain, 1)};
  const CameraModel cam = camera({0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 8, 6);
  const Lighting light = light_with(0.0);
  Renderer fresh;
  const std::uint64_t first = render_digest(fresh, items, cam, light, 1, true);
  Renderer r;
  image::RgbImage img;
  std::vector<GroundTruthBox> gt;
  // Stamps are written only when ground truth is asked for, so the first frames leave stamps that
  // the frame after the wrap would collide with if the wrap did not clear them; the frames in
  // between skip ground truth to keep the test quick (the counter advances either way).
  for (int i = 0; i < 65536; ++i) r.render(items, cam, light, 1, img, i < 2 ? &gt : nullptr);
  EXPECT_EQ(render_digest(r, items, cam, light, 1, true), first);
  EXPECT_EQ(first, 0x2235cd0442a9395dULL) << "digest " << hex(first);
}

}  // namespace
}  // namespace grasp::sim
