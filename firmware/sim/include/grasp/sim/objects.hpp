#pragma once
// The object catalogue: every object the simulated world can contain, with the metadata
// ground truth is queried by (colour words, material, shape, size class, category).
//
// Geometry: an object is a few primitive parts in the object's own frame, whose origin is
// the centre of the object's footprint on its support surface (z = 0 is the bottom, z up).
// Sizes are in metres. Colours are sRGB bytes chosen so the colour words are meaningful.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "grasp/proto/result.hpp"

namespace grasp::sim {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

enum class Primitive : std::uint8_t {
  kBox,       // size = full extents along local x, y, z
  kCylinder,  // axis along local z; size = (diameter x, diameter y, height)
  kSphere,    // ellipsoid; size = diameters along x, y, z
};

enum class Texture : std::uint8_t { kPlain, kWoodGrain, kBubbles, kBrushedMetal };

struct Part {
  Primitive primitive = Primitive::kBox;
  Eigen::Vector3d size_m = Eigen::Vector3d::Constant(0.04);
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  // part centre in the object frame
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();   // part orientation, R = Rz(y)·Ry(p)·Rx(r)
  Rgb colour;
  Texture texture = Texture::kPlain;
};

enum class SizeClass : std::uint8_t { kSmall, kMedium, kLarge };
std::string_view to_string(SizeClass s) noexcept;

struct ObjectSpec {
  std::string name;                    // unique, e.g. "pink bottle"
  std::vector<std::string> colours;    // colour words, primary first: {"black", "yellow"}
  std::vector<std::string> materials;  // primary first: {"plastic", "metal"}
  std::string shape;                   // "box", "cylinder", "sphere", "flat", "letter", "tool"
  SizeClass size = SizeClass::kMedium;
  std::string category;              // "block", "bottle", "tool", "stationery", ...
  std::vector<std::string> aliases;  // other names a person might use: "tape roll"
  bool paper_object = false;         // one of the paper's nine Table I objects
  std::vector<Part> parts;

  // Width of the object's true shape along the unit direction `u_object` (object frame): the
  // length of its projection onto that line. Unlike extents_m() this is exact for cylinders and
  // ellipsoids -- a tape roll is as wide as its diameter whichever way it is turned.
  [[nodiscard]] double width_along_m(const Eigen::Vector3d& u_object) const;
  // Axis-aligned extents of all parts in the object frame (computed from parts).
  [[nodiscard]] Eigen::Vector3d extents_m() const;
  // Centre of those extents in the object frame (z > 0: above the footprint).
  [[nodiscard]] Eigen::Vector3d centre_m() const;
  [[nodiscard]] bool has_colour(std::string_view word) const noexcept;
  [[nodiscard]] bool has_material(std::string_view word) const noexcept;
};

// All objects, in a fixed order (indices are stable within a build).
std::span<const ObjectSpec> catalogue() noexcept;
// Index into catalogue() by exact name or alias; kNotFound names the object.
Result<std::size_t> find_object(std::string_view name);

// The paper's nine Table I objects, in the paper's order (easy: 0-2, medium: 3-5, hard: 6-8).
std::span<const std::string_view> paper_objects() noexcept;

// Look-alike distractors for a target (used by the medium and hard levels), e.g. the
// orange block for the brown block. Names, in decreasing similarity.
std::vector<std::string_view> similar_objects(std::string_view target);

}  // namespace grasp::sim
