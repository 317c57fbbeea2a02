#pragma once
// A small software rasterizer for the sim cameras: pinhole projection, z-buffer
// (so occlusion is right), flat Lambert shading with a per-run light, procedural
// textures, seeded sensor noise, and per-object ground-truth boxes (visible and amodal).
//
// Pure C++ + Eigen (no OpenCV: the firmware cross-builds without it). Frames are grasp::image::RgbImage. Triangles of a
// few primitive meshes are clipped at the near plane and scan-converted with edge functions; cost is proportional to
// covered pixels, so a 640x480 frame renders in a few ms.
//
// Image coordinates: pixel (u, v) with (0, 0) the top-left corner of the top-left pixel,
// pixel centres at +0.5. Normalized boxes divide by width/height ((0,0) top-left, (1,1)
// bottom-right), as everywhere in GRASP.
//
// Lifecycle: construct once per camera (frame buffers are allocated for the largest size
// seen and reused; with ground truth on, a render allocates only two small per-object
// arrays). Not thread-safe: one Renderer per rendering thread.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/scene.hpp"
#include "grasp/sim/geometry.hpp"
#include "grasp/sim/objects.hpp"

namespace grasp::sim {

// 64-bit FNV-1a over the pixels (and size): a cheap frame fingerprint for determinism checks.
std::uint64_t image_hash(const image::RgbImage& img) noexcept;

struct CameraModel {
  Pose pose;  // camera -> world; camera axes are OpenCV's (x right, y down, z forward)
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  double near_m = 0.01;
  double far_m = 6.0;

  // Square pixels, principal point at the image centre, horizontal field of view hfov_deg.
  static CameraModel from_hfov(const Pose& pose, std::uint32_t width, std::uint32_t height, double hfov_deg);
  // Pixel coordinates of a world point; false when it is behind the near plane.
  bool project(const Eigen::Vector3d& world, Eigen::Vector2d& pixel) const;
  // Camera looking from `eye` at `target` with world up `up` (must not be parallel).
  static Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                      const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());
};

struct Lighting {
  Eigen::Vector3d to_light = Eigen::Vector3d(-0.3, -0.5, 1.0).normalized();  // world, unit
  double ambient = 0.40;
  double diffuse = 0.65;
  Eigen::Vector3d tint = Eigen::Vector3d::Ones();  // per-channel gain (colour temperature)
  double noise_sigma = 3.0;                        // sensor noise, 0-255 units (uniform, same sigma)
  Rgb background{196, 200, 206};                   // wall colour where nothing is drawn
};

// One thing to draw: a primitive part placed in the world.
struct DrawItem {
  Primitive primitive = Primitive::kBox;
  Pose pose;  // part frame -> world (part centre at pose.t)
  Eigen::Vector3d size_m = Eigen::Vector3d::Ones();
  Rgb colour;
  Texture texture = Texture::kPlain;
  std::uint16_t id = kStaticId;  // object index, or kStaticId for scenery
  static constexpr std::uint16_t kStaticId = 0xFFFF;
};

// Ground truth for one object in one rendered frame.
struct GroundTruthBox {
  std::uint16_t id = 0;  // object index in the world
  Box visible_box;       // normalized box of the object's visible pixels
  Box full_box;          // normalized box of its whole silhouette (ignoring occluders), clipped to the image
  std::uint32_t visible_px = 0;
  std::uint32_t full_px = 0;  // silhouette pixels inside the image
  [[nodiscard]] double visible_fraction() const noexcept {
    return full_px == 0 ? 0.0 : static_cast<double>(visible_px) / full_px;
  }
};

struct RenderStats {
  std::uint32_t triangles_drawn = 0;
  std::uint64_t pixels_shaded = 0;
};

class Renderer {
 public:
  Renderer();

  // Draw `items` as seen by `camera` into `out` (resized to the camera's size). `noise_seed`
  // seeds this frame's sensor noise (derive it from the run seed and the frame index).
  // When `gt` is non-null it receives one entry per object id that has any silhouette
  // pixel in the image, sorted by id.
  RenderStats render(std::span<const DrawItem> items, const CameraModel& camera, const Lighting& light,
                     std::uint64_t noise_seed, image::RgbImage& out, std::vector<GroundTruthBox>* gt = nullptr);

  // Object id per pixel of the last render (DrawItem::kStaticId where scenery or nothing is).
  [[nodiscard]] std::span<const std::uint16_t> id_buffer() const noexcept { return ids_; }

 private:
  struct Mesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<std::array<std::uint16_t, 3>> triangles;
    std::vector<Eigen::Vector3f> normals;  // per triangle, outward, unit
  };
  Mesh box_, cylinder_, sphere_;
  std::vector<float> inv_depth_;
  std::vector<std::uint16_t> ids_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t stamp_counter_ = 0;
  std::vector<Eigen::Vector3f> cam_vertices_;    // scratch, reused
  std::vector<Eigen::Vector3f> local_vertices_;  // scratch (scaled part-local, for textures)
  std::vector<std::int16_t> noise_;              // uniform noise values, built once per sigma
  double noise_sigma_ = -1.0;
};

}  // namespace grasp::sim
