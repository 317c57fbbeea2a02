#include "grasp/sim/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

namespace grasp::sim {

std::uint64_t image_hash(const image::RgbImage& img) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto mix = [&h](std::uint8_t b) {
    h ^= b;
    h *= 0x100000001b3ULL;
  };
  for (int i = 0; i < 4; ++i) mix(static_cast<std::uint8_t>(img.width >> (8 * i)));
  for (int i = 0; i < 4; ++i) mix(static_cast<std::uint8_t>(img.height >> (8 * i)));
  for (std::uint8_t b : img.pixels) mix(b);
  return h;
}

CameraModel CameraModel::from_hfov(const Pose& pose, std::uint32_t width, std::uint32_t height, double hfov_deg) {
  CameraModel c;
  c.pose = pose;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * deg_to_rad(hfov_deg));
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  return c;
}

bool CameraModel::project(const Eigen::Vector3d& world, Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d p = pose.inverse().apply(world);
  if (p.z() < near_m) return false;
  pixel = {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
  return true;
}

Pose CameraModel::look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();  // right
  const Eigen::Vector3d y = z.cross(x);                // down
  Pose p;
  p.R.col(0) = x;
  p.R.col(1) = y;
  p.R.col(2) = z;
  p.t = eye;
  return p;
}

namespace {

using V3 = Eigen::Vector3f;

// The renderer's float arithmetic is written out coefficient by coefficient, not as Eigen
// products, dot products or norms. Eigen's NEON kernels (aarch64, the Pi) compute a product with
// fused multiply-add intrinsics (vfmaq_f32, whatever -ffp-contract says) and sum a 3-vector as
// (a0 + a1) + a2, while on x86-64 (SSE2) it multiplies and adds separately and sums a0 + (a1 + a2).
// So an Eigen product rounded differently on the two machines: a vertex, an edge function or a
// shade one ulp apart flipped an edge pixel or a brightness step, 10-30 pixels per frame. Written
// out, with grasp_sim built with -ffp-contract=off (firmware/sim/CMakeLists.txt), every float
// operation here rounds the same on both: frames are bit-identical across architectures. The
// association is the one Eigen used on x86-64, so x86-64 frames are unchanged by this.
// Element-wise Eigen operations (+, -, scalar *, cwiseProduct) stay: they are exact per lane.
inline float dot(const V3& a, const V3& b) noexcept { return a.x() * b.x() + (a.y() * b.y() + a.z() * b.z()); }
inline V3 mul(const Eigen::Matrix3f& m, const V3& v) noexcept {
  return {m(0, 0) * v.x() + (m(0, 1) * v.y() + m(0, 2) * v.z()), m(1, 0) * v.x() + (m(1, 1) * v.y() + m(1, 2) * v.z()),
          m(2, 0) * v.x() + (m(2, 1) * v.y() + m(2, 2) * v.z())};
}
inline V3 cross(const V3& a, const V3& b) noexcept {
  return {a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x()};
}
inline V3 normalized(const V3& v) noexcept {
  const float n2 = dot(v, v);
  if (!(n2 > 0.0f)) return v;
  const float n = std::sqrt(n2);
  return {v.x() / n, v.y() / n, v.z() / n};
}
// Float to int for pixel bounds, clamped first: converting a float outside int's range is
// undefined (x86-64 gives INT_MIN, aarch64 saturates), so a vertex projected far off screen
// would cull a triangle on one machine and draw it on the other.
inline int to_int_clamped(float x) noexcept {
  constexpr float kLimit = 1.0e9f;
  if (!(x > -kLimit)) return -1000000000;  // also NaN
  if (x > kLimit) return 1000000000;
  return static_cast<int>(x);
}

template <typename MeshT>
void finish_mesh(MeshT& m) {
  m.normals.clear();
  for (auto& t : m.triangles) {
    const V3& a = m.vertices[t[0]];
    const V3& b = m.vertices[t[1]];
    const V3& c = m.vertices[t[2]];
    V3 n = cross(b - a, c - a);
    const V3 centroid = (a + b + c) / 3.0f;
    if (dot(n, centroid) < 0.0f) {  // convex, centred meshes: outward means away from the origin
      std::swap(t[1], t[2]);
      n = -n;
    }
    m.normals.push_back(normalized(n));
  }
}

template <typename MeshT>
void make_box(MeshT& m) {
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? 0.5f : -0.5f, (i & 2) ? 0.5f : -0.5f, (i & 4) ? 0.5f : -0.5f);
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back(
        {static_cast<std::uint16_t>(q[0]), static_cast<std::uint16_t>(q[1]), static_cast<std::uint16_t>(q[2])});
    m.triangles.push_back(
        {static_cast<std::uint16_t>(q[0]), static_cast<std::uint16_t>(q[2]), static_cast<std::uint16_t>(q[3])});
  }
  finish_mesh(m);
}

template <typename MeshT>
void make_cylinder(MeshT& m, int n) {
  // 0 = bottom centre, 1 = top centre, then (bottom_i, top_i) pairs.
  m.vertices.emplace_back(0.f, 0.f, -0.5f);
  m.vertices.emplace_back(0.f, 0.f, 0.5f);
  for (int i = 0; i < n; ++i) {
    const float a = 6.2831853f * static_cast<float>(i) / static_cast<float>(n);
    m.vertices.emplace_back(0.5f * std::cos(a), 0.5f * std::sin(a), -0.5f);
    m.vertices.emplace_back(0.5f * std::cos(a), 0.5f * std::sin(a), 0.5f);
  }
  for (int i = 0; i < n; ++i) {
    const auto b0 = static_cast<std::uint16_t>(2 + 2 * i), t0 = static_cast<std::uint16_t>(3 + 2 * i);
    const auto b1 = static_cast<std::uint16_t>(2 + 2 * ((i + 1) % n)),
               t1 = static_cast<std::uint16_t>(3 + 2 * ((i + 1) % n));
    m.triangles.push_back({b0, b1, t1});
    m.triangles.push_back({b0, t1, t0});
    m.triangles.push_back({0, b0, b1});
    m.triangles.push_back({1, t0, t1});
  }
  finish_mesh(m);
}

template <typename MeshT>
void make_sphere(MeshT& m, int stacks, int slices) {
  m.vertices.emplace_back(0.f, 0.f, -0.5f);
  for (int s = 1; s < stacks; ++s) {
    const float phi = 3.14159265f * (static_cast<float>(s) / static_cast<float>(stacks) - 0.5f);
    for (int i = 0; i < slices; ++i) {
      const float a = 6.2831853f * static_cast<float>(i) / static_cast<float>(slices);
      m.vertices.emplace_back(0.5f * std::cos(phi) * std::cos(a), 0.5f * std::cos(phi) * std::sin(a),
                              0.5f * std::sin(phi));
    }
  }
  m.vertices.emplace_back(0.f, 0.f, 0.5f);
  const auto top = static_cast<std::uint16_t>(m.vertices.size() - 1);
  auto ring = [slices](int s, int i) { return static_cast<std::uint16_t>(1 + (s - 1) * slices + (i % slices)); };
  for (int i = 0; i < slices; ++i) m.triangles.push_back({0, ring(1, i), ring(1, i + 1)});
  for (int s = 1; s + 1 < stacks; ++s) {
    for (int i = 0; i < slices; ++i) {
      m.triangles.push_back({ring(s, i), ring(s, i + 1), ring(s + 1, i + 1)});
      m.triangles.push_back({ring(s, i), ring(s + 1, i + 1), ring(s + 1, i)});
    }
  }
  for (int i = 0; i < slices; ++i) m.triangles.push_back({top, ring(stacks - 1, i), ring(stacks - 1, i + 1)});
  finish_mesh(m);
}

// Procedural textures as brightness multipliers of the part-local position (metres).
struct TextureLut {
  std::array<float, 256> sine{};
  TextureLut() {
    for (int i = 0; i < 256; ++i)
      sine[static_cast<std::size_t>(i)] = std::sin(6.2831853f * static_cast<float>(i) / 256.0f);
  }
};
const TextureLut& lut() {
  static const TextureLut l;
  return l;
}

inline std::uint32_t hash32(std::int32_t x) noexcept {
  auto h = static_cast<std::uint32_t>(x) * 0x9E3779B1u;
  h ^= h >> 15;
  h *= 0x85EBCA77u;
  h ^= h >> 13;
  return h;
}

inline float texture_gain(Texture t, const V3& p) noexcept {
  const auto& s = lut().sine;
  switch (t) {
    case Texture::kPlain:
      return 1.0f;
    case Texture::kWoodGrain: {
      // Wavy grain lines across x: ~7 mm period, warped by a slow sine of y, over ~8 cm bands.
      const int warp = static_cast<int>(p.y() * 180.0f) & 255;
      const int fine = static_cast<int>(p.x() * 36000.0f + 900.0f * s[static_cast<std::size_t>(warp)] + 65536.0f) & 255;
      const int coarse = static_cast<int>(p.x() * 3000.0f + 65536.0f) & 255;
      return 0.95f + 0.04f * s[static_cast<std::size_t>(fine)] + 0.03f * s[static_cast<std::size_t>(coarse)];
    }
    case Texture::kBubbles: {
      // Bright dots on a 1 cm grid.
      const float gx = p.x() * 100.0f, gy = p.y() * 100.0f;
      const float fx = gx - std::floor(gx) - 0.5f, fy = gy - std::floor(gy) - 0.5f;
      return (fx * fx + fy * fy) < 0.09f ? 1.12f : 0.92f;
    }
    case Texture::kBrushedMetal: {
      const auto h = hash32(static_cast<std::int32_t>(std::floor(p.y() * 4000.0f + p.z() * 4000.0f)));
      return 0.90f + 0.16f * static_cast<float>(h & 255u) / 255.0f;
    }
  }
  return 1.0f;
}

struct ClipVert {
  V3 cam;    // camera coordinates
  V3 local;  // scaled part-local coordinates (texture space)
};

// Clip a triangle to z >= near (Sutherland-Hodgman, one plane). Returns the vertex count (0, 3 or 4).
int clip_near(const std::array<ClipVert, 3>& in, float near, std::array<ClipVert, 4>& out) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const ClipVert& a = in[static_cast<std::size_t>(i)];
    const ClipVert& b = in[static_cast<std::size_t>((i + 1) % 3)];
    const bool ain = a.cam.z() >= near, bin = b.cam.z() >= near;
    if (ain) out[static_cast<std::size_t>(n++)] = a;
    if (ain != bin) {
      const float t = (near - a.cam.z()) / (b.cam.z() - a.cam.z());
      out[static_cast<std::size_t>(n++)] = ClipVert{a.cam + t * (b.cam - a.cam), a.local + t * (b.local - a.local)};
    }
  }
  return n;
}

// Sensor noise: a fixed table of uniform values, read from a seeded random offset per row.
constexpr std::size_t kNoiseTable = 65536;

// One object's silhouette or visible pixels: their count and bounding box.
struct PixelAcc {
  std::uint32_t px = 0;
  int u0 = 1 << 30, v0 = 1 << 30, u1 = -1, v1 = -1;
  void add(int u, int v) {
    ++px;
    u0 = std::min(u0, u);
    v0 = std::min(v0, v);
    u1 = std::max(u1, u);
    v1 = std::max(v1, v);
  }
};

// The frame's constants, in the float arithmetic the rasterizer works in.
struct FrameSetup {
  Eigen::Matrix3f Rwc;  // world -> camera
  V3 twc;
  V3 cam_pos;   // camera centre, world
  V3 to_light;  // world, unit
  float fx, fy, cx, cy;
  float near, inv_far;
  std::array<float, 3> tint;
  float ambient, diffuse;
  int W, H;
};

FrameSetup make_frame_setup(const CameraModel& camera, const Lighting& light) {
  FrameSetup f;
  const Pose world_to_cam = camera.pose.inverse();
  f.Rwc = world_to_cam.R.cast<float>();
  f.twc = world_to_cam.t.cast<float>();
  f.cam_pos = camera.pose.t.cast<float>();
  // Normalized in double ((x² + y²) + z², Eigen's order for a double 3-vector on x86-64), then
  // rounded to float.
  const Eigen::Vector3d& tl = light.to_light;
  const double tl_n = std::sqrt(tl.x() * tl.x() + tl.y() * tl.y() + tl.z() * tl.z());
  f.to_light =
      V3(static_cast<float>(tl.x() / tl_n), static_cast<float>(tl.y() / tl_n), static_cast<float>(tl.z() / tl_n));
  f.fx = static_cast<float>(camera.fx);
  f.fy = static_cast<float>(camera.fy);
  f.cx = static_cast<float>(camera.cx);
  f.cy = static_cast<float>(camera.cy);
  f.near = static_cast<float>(camera.near_m);
  f.inv_far = static_cast<float>(1.0 / camera.far_m);
  f.tint = {static_cast<float>(light.tint.x()), static_cast<float>(light.tint.y()), static_cast<float>(light.tint.z())};
  f.ambient = static_cast<float>(light.ambient);
  f.diffuse = static_cast<float>(light.diffuse);
  f.W = static_cast<int>(camera.width);
  f.H = static_cast<int>(camera.height);
  return f;
}

// The frame's buffers, W x H each (rgb three bytes a pixel).
struct FrameBuffers {
  std::uint8_t* rgb;
  float* inv_depth;
  std::uint16_t* ids;
  std::uint32_t* stamp;
  std::size_t W;
};

// What a triangle of one item draws: its shaded colour, texture and id, and where its silhouette
// goes (acc is null for scenery or without ground truth).
struct Surface {
  std::uint16_t id;
  Texture texture;
  std::array<float, 3> col;
  std::array<std::uint8_t, 3> col8;
  std::uint32_t stamp;
  PixelAcc* acc;
};

// A screen-space triangle ready to scan: edge functions e_k(x, y) = A_k x + B_k y + C_k (for the
// edge opposite vertex k, positive inside), 1/z and the perspective-weighted texture coordinates
// at the vertices, and the clipped pixel bounds.
struct ScanTriangle {
  std::array<float, 3> A, B, C;
  std::array<float, 3> iz;
  std::array<V3, 3> lz;
  float inv_area, dz_dx;
  V3 dl_dx;
  int u_lo, u_hi, v_lo, v_hi;
  bool textured;
};

// Shade row pv of a triangle: only the exact span where all three edge functions are >= 0, so
// large triangles (table, floor) cost only the pixels they cover, not their bounding box.
void scan_row(const ScanTriangle& t, int pv, const Surface& sf, FrameBuffers& fb, RenderStats& stats) {
  const float py = static_cast<float>(pv) + 0.5f;
  float x_lo = static_cast<float>(t.u_lo) + 0.5f, x_hi = static_cast<float>(t.u_hi) + 0.5f;
  bool empty = false;
  const float Rs[3] = {t.B[0] * py + t.C[0], t.B[1] * py + t.C[1], t.B[2] * py + t.C[2]};
  for (std::size_t k = 0; k < 3; ++k) {
    if (t.A[k] > 0.0f)
      x_lo = std::max(x_lo, -Rs[k] / t.A[k]);
    else if (t.A[k] < 0.0f)
      x_hi = std::min(x_hi, -Rs[k] / t.A[k]);
    else if (Rs[k] < 0.0f)
      empty = true;
  }
  if (empty || x_lo > x_hi) return;
  const int s_lo = std::max(t.u_lo, to_int_clamped(std::ceil(x_lo - 0.5f)));
  const int s_hi = std::min(t.u_hi, to_int_clamped(std::floor(x_hi - 0.5f)));
  if (s_lo > s_hi) return;
  const float px0 = static_cast<float>(s_lo) + 0.5f;
  const auto& A = t.A;
  const auto& iz = t.iz;
  const auto& lz = t.lz;
  // 1/z and the perspective-weighted texture coordinates are affine in screen x,
  // so step them instead of recomputing barycentrics per pixel.
  float z_inv = (A[0] * iz[0] + A[1] * iz[1] + A[2] * iz[2]) * t.inv_area * px0 +
                (Rs[0] * iz[0] + Rs[1] * iz[1] + Rs[2] * iz[2]) * t.inv_area;
  const std::size_t row = static_cast<std::size_t>(pv) * fb.W;
  V3 lnum = V3::Zero();
  if (t.textured)
    lnum = ((A[0] * px0 + Rs[0]) * lz[0] + (A[1] * px0 + Rs[1]) * lz[1] + (A[2] * px0 + Rs[2]) * lz[2]) * t.inv_area;
  for (int pu = s_lo; pu <= s_hi; ++pu, z_inv += t.dz_dx, lnum += t.dl_dx) {
    const std::size_t p = row + static_cast<std::size_t>(pu);
    if (sf.acc != nullptr && fb.stamp[p] != sf.stamp) {
      fb.stamp[p] = sf.stamp;
      sf.acc->add(pu, pv);
    }
    if (z_inv <= fb.inv_depth[p]) continue;
    fb.inv_depth[p] = z_inv;
    fb.ids[p] = sf.id;
    std::uint8_t* o = fb.rgb + 3 * p;
    if (t.textured) {
      const float g = texture_gain(sf.texture, lnum / z_inv);
      for (std::size_t k = 0; k < 3; ++k) o[k] = static_cast<std::uint8_t>(std::min(255.0f, sf.col[k] * g));
    } else {
      o[0] = sf.col8[0];
      o[1] = sf.col8[1];
      o[2] = sf.col8[2];
    }
    ++stats.pixels_shaded;
  }
}

// Project a camera-space triangle (in front of the near plane) and scan-convert it.
void rasterize(std::array<const ClipVert*, 3> v, const FrameSetup& fs, const Surface& sf, FrameBuffers& fb,
               RenderStats& stats) {
  float sx[3], sy[3];
  ScanTriangle t;
  auto& iz = t.iz;
  bool all_far = true;
  for (std::size_t k = 0; k < 3; ++k) {
    iz[k] = 1.0f / v[k]->cam.z();
    sx[k] = fs.fx * v[k]->cam.x() * iz[k] + fs.cx;
    sy[k] = fs.fy * v[k]->cam.y() * iz[k] + fs.cy;
    all_far = all_far && iz[k] < fs.inv_far;
  }
  if (all_far) return;
  float area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sy[1] - sy[0]) * (sx[2] - sx[0]);
  if (std::abs(area) < 1e-8f) return;
  if (area < 0.0f) {  // make the edge functions positive inside
    std::swap(sx[1], sx[2]);
    std::swap(sy[1], sy[2]);
    std::swap(iz[1], iz[2]);
    std::swap(v[1], v[2]);
    area = -area;
  }
  t.u_lo = std::max(0, to_int_clamped(std::floor(std::min({sx[0], sx[1], sx[2]}))));
  t.u_hi = std::min(fs.W - 1, to_int_clamped(std::ceil(std::max({sx[0], sx[1], sx[2]}))));
  t.v_lo = std::max(0, to_int_clamped(std::floor(std::min({sy[0], sy[1], sy[2]}))));
  t.v_hi = std::min(fs.H - 1, to_int_clamped(std::ceil(std::max({sy[0], sy[1], sy[2]}))));
  if (t.u_lo > t.u_hi || t.v_lo > t.v_hi) return;
  ++stats.triangles_drawn;
  t.inv_area = 1.0f / area;
  t.A = {sy[1] - sy[2], sy[2] - sy[0], sy[0] - sy[1]};
  t.B = {sx[2] - sx[1], sx[0] - sx[2], sx[1] - sx[0]};
  t.C = {sx[1] * sy[2] - sx[2] * sy[1], sx[2] * sy[0] - sx[0] * sy[2], sx[0] * sy[1] - sx[1] * sy[0]};
  t.textured = sf.texture != Texture::kPlain;
  t.lz = {V3::Zero(), V3::Zero(), V3::Zero()};
  if (t.textured)
    for (std::size_t k = 0; k < 3; ++k) t.lz[k] = v[k]->local * iz[k];
  const auto& A = t.A;
  const auto& lz = t.lz;
  t.dz_dx = (A[0] * iz[0] + A[1] * iz[1] + A[2] * iz[2]) * t.inv_area;
  t.dl_dx = t.textured ? V3((A[0] * lz[0] + A[1] * lz[1] + A[2] * lz[2]) * t.inv_area) : V3::Zero();
  for (int pv = t.v_lo; pv <= t.v_hi; ++pv) scan_row(t, pv, sf, fb, stats);
}

// One item placed for this frame: its transform and albedo in float, and its vertices in camera
// and in scaled part-local coordinates.
struct PlacedItem {
  Eigen::Matrix3f Rw;  // part -> world
  V3 tw;
  V3 scale;
  std::array<float, 3> albedo;
  std::span<const V3> cam_vertices;
  std::span<const V3> local_vertices;
};

// Shade one face of an item, clip it at the near plane and rasterize what is left.
void draw_face(const PlacedItem& pi, const std::array<std::uint16_t, 3>& tri, const V3& normal, const FrameSetup& fs,
               Surface sf, FrameBuffers& fb, RenderStats& stats) {
  // World normal of a scaled part: R · (n / s).
  const V3 nw = normalized(mul(pi.Rw, normal.cwiseQuotient(pi.scale)));
  const V3 p0w = mul(pi.Rw, pi.local_vertices[tri[0]]) + pi.tw;
  if (dot(nw, p0w - fs.cam_pos) >= 0.0f) return;  // back face
  const float lambert = std::max(0.0f, dot(nw, fs.to_light));
  const float shade = fs.ambient + fs.diffuse * lambert;
  for (std::size_t k = 0; k < 3; ++k) {
    sf.col[k] = pi.albedo[k] * shade * fs.tint[k];
    sf.col8[k] = static_cast<std::uint8_t>(std::min(255.0f, sf.col[k]));
  }

  std::array<ClipVert, 3> in;
  for (std::size_t k = 0; k < 3; ++k) in[k] = {pi.cam_vertices[tri[k]], pi.local_vertices[tri[k]]};
  std::array<ClipVert, 4> poly;
  int n = 3;
  if (in[0].cam.z() < fs.near || in[1].cam.z() < fs.near || in[2].cam.z() < fs.near) {
    n = clip_near(in, fs.near, poly);
    if (n < 3) return;
  } else {
    poly[0] = in[0];
    poly[1] = in[1];
    poly[2] = in[2];
  }
  // Fan-triangulate the clipped polygon.
  for (int f = 1; f + 1 < n; ++f) {
    rasterize({&poly[0], &poly[static_cast<std::size_t>(f)], &poly[static_cast<std::size_t>(f) + 1]}, fs, sf, fb,
              stats);
  }
}

// Sensor noise: uniform, zero-mean, standard deviation sigma (a uniform byte has sd 73.9). A
// 64 KiB table of uniform bytes (fixed) is read from a seeded random offset per row, so the
// per-byte work is one saturating add the compiler vectorizes. `table` and `table_sigma` cache the
// table across frames: it is rebuilt when the sigma or the row length changes.
void add_sensor_noise(double sigma, std::uint64_t seed, std::vector<std::int16_t>& table, double& table_sigma,
                      image::RgbImage& out) {
  const std::size_t row_bytes = static_cast<std::size_t>(out.width) * 3;
  if (table.size() != kNoiseTable + row_bytes || table_sigma != sigma) {
    std::array<std::int16_t, 256> nl{};
    const double k = sigma / 73.9;
    for (int b = 0; b < 256; ++b)
      nl[static_cast<std::size_t>(b)] = static_cast<std::int16_t>(std::lround((b - 127.5) * k));
    table.resize(kNoiseTable + row_bytes);
    std::uint64_t s = 0x5EED5EED5EEDULL;
    for (std::size_t i = 0; i < table.size(); ++i) {
      std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      table[i] = nl[static_cast<std::size_t>((z ^ (z >> 31)) & 255u)];
    }
    table_sigma = sigma;
  }
  std::uint64_t s = seed;
  for (std::uint32_t pv = 0; pv < out.height; ++pv) {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    const std::int16_t* n = table.data() + (z % kNoiseTable);
    std::uint8_t* px = out.pixels.data() + static_cast<std::size_t>(pv) * row_bytes;
    for (std::size_t i = 0; i < row_bytes; ++i) {
      const int v = px[i] + n[i];
      px[i] = static_cast<std::uint8_t>(std::clamp(v, 0, 255));
    }
  }
}

// Ground truth from the silhouettes (`full`, accumulated while drawing) and the visible pixels
// (counted from the id buffer): one entry per object with any silhouette pixel, sorted by id.
void collect_ground_truth(std::span<const PixelAcc> full, std::span<const std::uint16_t> ids, std::uint32_t W,
                          std::uint32_t H, std::vector<GroundTruthBox>& gt) {
  gt.clear();
  std::vector<PixelAcc> vis(full.size());
  for (std::uint32_t pv = 0; pv < H; ++pv) {
    const std::uint16_t* row = ids.data() + static_cast<std::size_t>(pv) * W;
    for (std::uint32_t pu = 0; pu < W; ++pu)
      if (row[pu] != DrawItem::kStaticId) vis[row[pu]].add(static_cast<int>(pu), static_cast<int>(pv));
  }
  auto to_box = [W, H](const PixelAcc& a) {
    Box b;
    if (a.px == 0) return b;
    b.w = static_cast<double>(a.u1 + 1 - a.u0) / W;
    b.h = static_cast<double>(a.v1 + 1 - a.v0) / H;
    b.cx = (a.u0 + 0.5 * (a.u1 + 1 - a.u0)) / W;
    b.cy = (a.v0 + 0.5 * (a.v1 + 1 - a.v0)) / H;
    return b;
  };
  for (std::size_t id = 0; id < full.size(); ++id) {
    if (full[id].px == 0) continue;
    GroundTruthBox g;
    g.id = static_cast<std::uint16_t>(id);
    g.full_px = full[id].px;
    g.full_box = to_box(full[id]);
    g.visible_px = vis[id].px;
    g.visible_box = to_box(vis[id]);
    gt.push_back(g);
  }
}

}  // namespace

Renderer::Renderer() {
  make_box(box_);
  make_cylinder(cylinder_, 20);
  make_sphere(sphere_, 8, 14);
}

RenderStats Renderer::render(std::span<const DrawItem> items, const CameraModel& camera, const Lighting& light,
                             std::uint64_t noise_seed, image::RgbImage& out, std::vector<GroundTruthBox>* gt) {
  RenderStats stats;
  const std::uint32_t W = camera.width, H = camera.height;
  const std::size_t npx = static_cast<std::size_t>(W) * H;
  out.resize(W, H);
  if (inv_depth_.size() < npx) {
    inv_depth_.resize(npx);
    ids_.resize(npx);
    stamp_.assign(npx, 0);
  }
  ids_.resize(npx);  // id_buffer() reports exactly this frame's size
  std::fill(inv_depth_.begin(), inv_depth_.begin() + static_cast<std::ptrdiff_t>(npx), 0.0f);
  std::fill(ids_.begin(), ids_.end(), DrawItem::kStaticId);
  for (std::size_t i = 0; i < npx; ++i) {
    out.pixels[3 * i] = light.background.r;
    out.pixels[3 * i + 1] = light.background.g;
    out.pixels[3 * i + 2] = light.background.b;
  }
  // Silhouette stamps: (frame << 16 | id); clearing on wrap keeps them exact forever.
  stamp_counter_ = (stamp_counter_ + 1) & 0xFFFFu;
  if (stamp_counter_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    stamp_counter_ = 1;
  }

  std::uint16_t max_id = 0;
  for (const DrawItem& it : items)
    if (it.id != DrawItem::kStaticId) max_id = std::max(max_id, static_cast<std::uint16_t>(it.id + 1));
  std::vector<PixelAcc> full(gt ? max_id : 0);

  const FrameSetup fs = make_frame_setup(camera, light);
  FrameBuffers fb{out.pixels.data(), inv_depth_.data(), ids_.data(), stamp_.data(), W};
  for (const DrawItem& it : items) {
    const Mesh& mesh = it.primitive == Primitive::kBox        ? box_
                       : it.primitive == Primitive::kCylinder ? cylinder_
                                                              : sphere_;
    PlacedItem pi;
    pi.scale = it.size_m.cast<float>();
    pi.Rw = it.pose.R.cast<float>();
    pi.tw = it.pose.t.cast<float>();
    // Cheap whole-item cull: bounding sphere entirely behind the near plane.
    {
      const V3 c = mul(fs.Rwc, pi.tw) + fs.twc;
      if (c.z() + 0.5f * std::sqrt(dot(pi.scale, pi.scale)) < fs.near) continue;
    }
    cam_vertices_.resize(mesh.vertices.size());
    local_vertices_.resize(mesh.vertices.size());
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const V3 l = mesh.vertices[i].cwiseProduct(pi.scale);
      local_vertices_[i] = l;
      cam_vertices_[i] = mul(fs.Rwc, mul(pi.Rw, l) + pi.tw) + fs.twc;
    }
    pi.albedo = {static_cast<float>(it.colour.r), static_cast<float>(it.colour.g), static_cast<float>(it.colour.b)};
    pi.cam_vertices = cam_vertices_;
    pi.local_vertices = local_vertices_;
    const bool is_object = it.id != DrawItem::kStaticId && gt != nullptr;
    const Surface sf{it.id, it.texture, {}, {}, (stamp_counter_ << 16) | it.id, is_object ? &full[it.id] : nullptr};
    for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti)
      draw_face(pi, mesh.triangles[ti], mesh.normals[ti], fs, sf, fb, stats);
  }

  if (light.noise_sigma > 0.0) add_sensor_noise(light.noise_sigma, noise_seed, noise_, noise_sigma_, out);
  if (gt != nullptr) collect_ground_truth(full, ids_, W, H, *gt);
  return stats;
}

}  // namespace grasp::sim
