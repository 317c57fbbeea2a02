#include "grasp/sim/objects.hpp"

#include "grasp/sim/geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>

namespace grasp::sim {

std::string_view to_string(SizeClass s) noexcept {
  switch (s) {
    case SizeClass::kSmall:
      return "small";
    case SizeClass::kMedium:
      return "medium";
    case SizeClass::kLarge:
      return "large";
  }
  return "medium";
}

namespace {

constexpr double kHalfPi = 1.5707963267948966;

Part box(double sx, double sy, double sz, Rgb c, double x = 0, double y = 0, double z = -1, double yaw = 0,
         Texture t = Texture::kPlain) {
  Part p;
  p.primitive = Primitive::kBox;
  p.size_m = {sx, sy, sz};
  p.offset_m = {x, y, z < 0 ? sz / 2 : z};
  p.rpy_rad = {0, 0, yaw};
  p.colour = c;
  p.texture = t;
  return p;
}

// Upright cylinder standing on the support.
Part upright(double d, double h, Rgb c, double x = 0, double y = 0, double z_bottom = 0, Texture t = Texture::kPlain) {
  Part p;
  p.primitive = Primitive::kCylinder;
  p.size_m = {d, d, h};
  p.offset_m = {x, y, z_bottom + h / 2};
  p.colour = c;
  p.texture = t;
  return p;
}

// Cylinder lying along the object's x axis, resting on the support; x is its centre.
Part lying(double d, double len, Rgb c, double x, double z_centre = -1, Texture t = Texture::kPlain) {
  Part p;
  p.primitive = Primitive::kCylinder;
  p.size_m = {d, d, len};
  p.offset_m = {x, 0, z_centre < 0 ? d / 2 : z_centre};
  p.rpy_rad = {0, kHalfPi, 0};
  p.colour = c;
  p.texture = t;
  return p;
}

Part ellipsoid(double sx, double sy, double sz, Rgb c, double x = 0, double y = 0) {
  Part p;
  p.primitive = Primitive::kSphere;
  p.size_m = {sx, sy, sz};
  p.offset_m = {x, y, sz / 2};
  p.colour = c;
  return p;
}

ObjectSpec make(std::string name, std::vector<std::string> colours, std::vector<std::string> materials,
                std::string shape, SizeClass size, std::string category, std::vector<Part> parts,
                std::vector<std::string> aliases = {}, bool paper = false) {
  ObjectSpec o;
  o.name = std::move(name);
  o.colours = std::move(colours);
  o.materials = std::move(materials);
  o.shape = std::move(shape);
  o.size = size;
  o.category = std::move(category);
  o.parts = std::move(parts);
  o.aliases = std::move(aliases);
  o.paper_object = paper;
  return o;
}

// sRGB colours. Named so the colour word a person would use is the one in `colours`.
constexpr Rgb kBrown{120, 74, 38}, kDarkBrown{96, 58, 30}, kTan{202, 164, 112}, kOrange{232, 118, 28};
constexpr Rgb kPink{240, 128, 170}, kRed{196, 32, 36}, kYellow{236, 200, 28}, kCream{232, 222, 186};
constexpr Rgb kMagenta{206, 28, 156}, kDarkMagenta{150, 18, 112}, kPurple{112, 44, 170};
constexpr Rgb kLime{150, 218, 40}, kDarkGreen{32, 112, 52}, kBlack{28, 28, 30}, kSteel{168, 172, 178};
constexpr Rgb kSilver{190, 192, 198}, kBlue{30, 72, 204}, kLightBlue{52, 110, 224}, kWhite{238, 238, 234};
constexpr Rgb kBubble{214, 226, 236}, kCore{150, 112, 70}, kApple{122, 190, 62}, kCardboard{182, 142, 96};

std::vector<ObjectSpec> build_catalogue() {
  using S = SizeClass;
  std::vector<ObjectSpec> c;
  // --- the paper's nine (Table I) ---
  c.push_back(make("brown block", {"brown"}, {"wood"}, "box", S::kSmall, "block",
                   {box(0.045, 0.045, 0.045, kBrown, 0, 0, -1, 0, Texture::kWoodGrain)}, {"wooden block"}, true));
  c.push_back(make("bubble wrap", {"white", "clear"}, {"plastic"}, "flat", S::kMedium, "packaging",
                   {box(0.10, 0.07, 0.02, kBubble, 0, 0, -1, 0, Texture::kBubbles)}, {"bubblewrap"}, true));
  c.push_back(make("pink bottle", {"pink"}, {"plastic"}, "cylinder", S::kMedium, "bottle",
                   {upright(0.05, 0.12, kPink), upright(0.026, 0.03, kWhite, 0, 0, 0.12)}, {"bottle"}, true));
  c.push_back(make("brown rectangular prism", {"brown"}, {"cardboard"}, "box", S::kMedium, "block",
                   {box(0.09, 0.035, 0.035, kDarkBrown, 0, 0, -1, 0, Texture::kWoodGrain)},
                   {"brown rect prism", "brown prism", "rectangular prism"}, true));
  c.push_back(make("yellow tape", {"yellow"}, {"plastic"}, "cylinder", S::kMedium, "tape",
                   {upright(0.075, 0.025, kYellow), upright(0.042, 0.0262, kCore)}, {"tape", "tape roll"}, true));
  c.push_back(make("letter T", {"red"}, {"foam"}, "letter", S::kMedium, "letter",
                   {box(0.08, 0.02, 0.015, kRed, 0, 0.03), box(0.02, 0.06, 0.015, kRed, 0, -0.01)}, {"letter 'T'", "T"},
                   true));
  c.push_back(make("black and yellow screwdriver", {"black", "yellow"}, {"plastic", "metal"}, "tool", S::kMedium,
                   "tool",
                   {lying(0.03, 0.05, kBlack, -0.065), lying(0.03, 0.05, kYellow, -0.015),
                    lying(0.006, 0.08, kSteel, 0.05, 0.015, Texture::kBrushedMetal)},
                   {"black & yellow screwdriver", "screwdriver"}, true));
  c.push_back(make("magenta marker", {"magenta"}, {"plastic"}, "cylinder", S::kSmall, "stationery",
                   {lying(0.018, 0.10, kMagenta, -0.0175), lying(0.02, 0.035, kDarkMagenta, 0.05, 0.009)}, {"marker"},
                   true));
  c.push_back(make("lime green scissors", {"lime green", "green"}, {"metal", "plastic"}, "tool", S::kMedium, "scissors",
                   {box(0.09, 0.012, 0.004, kSteel, 0.035, 0.004, -1, 0.14, Texture::kBrushedMetal),
                    box(0.09, 0.012, 0.004, kSteel, 0.035, -0.004, 0.006, -0.14, Texture::kBrushedMetal),
                    upright(0.035, 0.008, kLime, -0.035, 0.02), upright(0.035, 0.008, kLime, -0.035, -0.02)},
                   {"scissors"}, true));
  // --- look-alike distractors (medium, hard) ---
  c.push_back(make("orange block", {"orange"}, {"wood"}, "box", S::kSmall, "block",
                   {box(0.045, 0.045, 0.045, kOrange, 0, 0, -1, 0, Texture::kWoodGrain)}));
  c.push_back(make("brown cylinder", {"brown"}, {"cardboard"}, "cylinder", S::kSmall, "block",
                   {upright(0.04, 0.06, kBrown)}, {"cardboard tube"}));
  c.push_back(make("tan rectangular prism", {"tan", "beige"}, {"wood"}, "box", S::kMedium, "block",
                   {box(0.09, 0.035, 0.035, kTan, 0, 0, -1, 0, Texture::kWoodGrain)}, {"tan prism"}));
  c.push_back(make("red bottle", {"red"}, {"plastic"}, "cylinder", S::kMedium, "bottle",
                   {upright(0.05, 0.12, kRed), upright(0.026, 0.03, kWhite, 0, 0, 0.12)}));
  c.push_back(make("pink highlighter", {"pink"}, {"plastic"}, "cylinder", S::kSmall, "stationery",
                   {lying(0.022, 0.12, kPink, 0)}, {"highlighter"}));
  c.push_back(make("orange tape", {"orange"}, {"plastic"}, "cylinder", S::kMedium, "tape",
                   {upright(0.075, 0.025, kOrange), upright(0.042, 0.0262, kCore)}));
  c.push_back(make("white tape", {"white", "cream"}, {"paper"}, "cylinder", S::kMedium, "tape",
                   {upright(0.07, 0.022, kCream), upright(0.042, 0.0232, kCore)}, {"masking tape"}));
  c.push_back(make("letter L", {"red"}, {"foam"}, "letter", S::kMedium, "letter",
                   {box(0.02, 0.08, 0.015, kRed, -0.02, 0), box(0.06, 0.02, 0.015, kRed, 0.01, -0.03)}));
  c.push_back(make("letter I", {"red"}, {"foam"}, "letter", S::kSmall, "letter", {box(0.02, 0.08, 0.015, kRed)}));
  c.push_back(make("black and red screwdriver", {"black", "red"}, {"plastic", "metal"}, "tool", S::kMedium, "tool",
                   {lying(0.03, 0.05, kBlack, -0.065), lying(0.03, 0.05, kRed, -0.015),
                    lying(0.006, 0.08, kSteel, 0.05, 0.015, Texture::kBrushedMetal)}));
  c.push_back(make("purple marker", {"purple"}, {"plastic"}, "cylinder", S::kSmall, "stationery",
                   {lying(0.018, 0.10, kPurple, -0.0175), lying(0.02, 0.035, kBlack, 0.05, 0.009)}));
  c.push_back(
      make("green scissors", {"green", "dark green"}, {"metal", "plastic"}, "tool", S::kMedium, "scissors",
           {box(0.09, 0.012, 0.004, kSteel, 0.035, 0.004, -1, 0.14, Texture::kBrushedMetal),
            box(0.09, 0.012, 0.004, kSteel, 0.035, -0.004, 0.006, -0.14, Texture::kBrushedMetal),
            upright(0.035, 0.008, kDarkGreen, -0.035, 0.02), upright(0.035, 0.008, kDarkGreen, -0.035, -0.02)}));
  c.push_back(make("lime green marker", {"lime green", "green"}, {"plastic"}, "cylinder", S::kSmall, "stationery",
                   {lying(0.018, 0.10, kLime, -0.0175), lying(0.02, 0.035, kBlack, 0.05, 0.009)}));
  c.push_back(make("white paper", {"white"}, {"paper"}, "flat", S::kMedium, "paper", {box(0.10, 0.08, 0.004, kWhite)},
                   {"sheet of paper"}));
  // --- blue objects ("put the blue objects on the top shelf") ---
  c.push_back(make("blue cup", {"blue"}, {"plastic"}, "cylinder", S::kMedium, "container",
                   {upright(0.065, 0.085, kBlue)}, {"cup"}));
  c.push_back(make("blue block", {"blue"}, {"wood"}, "box", S::kSmall, "block",
                   {box(0.045, 0.045, 0.045, kLightBlue, 0, 0, -1, 0, Texture::kWoodGrain)}));
  c.push_back(make("blue ball", {"blue"}, {"rubber"}, "sphere", S::kSmall, "toy", {ellipsoid(0.06, 0.06, 0.06, kBlue)},
                   {"ball"}));
  // --- metal things ("... and the metal things on the bottom two shelves") ---
  c.push_back(make("metal can", {"silver", "grey"}, {"metal"}, "cylinder", S::kMedium, "container",
                   {upright(0.066, 0.11, kSilver, 0, 0, 0, Texture::kBrushedMetal)}, {"can", "tin can"}));
  c.push_back(make("wrench", {"silver", "grey"}, {"metal"}, "tool", S::kMedium, "tool",
                   {box(0.13, 0.018, 0.008, kSteel, -0.015, 0, -1, 0, Texture::kBrushedMetal),
                    box(0.035, 0.035, 0.008, kSteel, 0.065, 0, -1, 0, Texture::kBrushedMetal)},
                   {"spanner"}));
  c.push_back(make("spoon", {"silver"}, {"metal"}, "utensil", S::kSmall, "utensil",
                   {box(0.10, 0.012, 0.004, kSilver, -0.035, 0, -1, 0, Texture::kBrushedMetal),
                    ellipsoid(0.045, 0.03, 0.012, kSilver, 0.04, 0)},
                   {"metal spoon"}));
  // --- generic clutter (hard) ---
  c.push_back(make("green apple", {"green"}, {"organic"}, "sphere", S::kMedium, "food",
                   {ellipsoid(0.07, 0.07, 0.065, kApple)}, {"apple"}));
  c.push_back(make("white mug", {"white"}, {"ceramic"}, "cylinder", S::kMedium, "container",
                   {upright(0.08, 0.09, kWhite)}, {"mug"}));
  c.push_back(make("cardboard box", {"brown", "tan"}, {"cardboard"}, "box", S::kLarge, "box",
                   {box(0.12, 0.10, 0.07, kCardboard)}, {"box"}));
  return c;
}

const std::vector<ObjectSpec>& cat() {
  static const std::vector<ObjectSpec> c = build_catalogue();
  return c;
}

constexpr std::array<std::string_view, 9> kPaper = {"brown block",
                                                    "bubble wrap",
                                                    "pink bottle",
                                                    "brown rectangular prism",
                                                    "yellow tape",
                                                    "letter T",
                                                    "black and yellow screwdriver",
                                                    "magenta marker",
                                                    "lime green scissors"};

void part_bounds(const Part& p, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  // Conservative for cylinders/spheres: the rotated box of their extents.
  const Eigen::Matrix3d r = rpy_matrix(p.rpy_rad);
  const Eigen::Vector3d half = 0.5 * p.size_m;
  const Eigen::Vector3d e = r.cwiseAbs() * half;
  lo = lo.cwiseMin(p.offset_m - e);
  hi = hi.cwiseMax(p.offset_m + e);
}

}  // namespace

double ObjectSpec::width_along_m(const Eigen::Vector3d& u_object) const {
  if (parts.empty()) return 0.0;
  double lo = 1e9, hi = -1e9;
  for (const Part& p : parts) {
    // Support half-width of the part along u, in the part's own frame.
    const Eigen::Vector3d u = rpy_matrix(p.rpy_rad).transpose() * u_object;
    const Eigen::Vector3d half = 0.5 * p.size_m;
    double h = 0.0;
    switch (p.primitive) {
      case Primitive::kBox:
        h = half.cwiseProduct(u.cwiseAbs()).sum();
        break;
      case Primitive::kCylinder:
        // Elliptic cross-section (radii half.x, half.y) swept along z.
        h = std::abs(u.z()) * half.z() + std::hypot(u.x() * half.x(), u.y() * half.y());
        break;
      case Primitive::kSphere:
        h = half.cwiseProduct(u).norm();
        break;
    }
    const double c = p.offset_m.dot(u_object);
    lo = std::min(lo, c - h);
    hi = std::max(hi, c + h);
  }
  return hi - lo;
}

Eigen::Vector3d ObjectSpec::extents_m() const {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const Part& p : parts) part_bounds(p, lo, hi);
  return parts.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(hi - lo);
}

Eigen::Vector3d ObjectSpec::centre_m() const {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const Part& p : parts) part_bounds(p, lo, hi);
  return parts.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.5 * (hi + lo));
}

bool ObjectSpec::has_colour(std::string_view word) const noexcept {
  return std::find(colours.begin(), colours.end(), word) != colours.end();
}
bool ObjectSpec::has_material(std::string_view word) const noexcept {
  return std::find(materials.begin(), materials.end(), word) != materials.end();
}

std::span<const ObjectSpec> catalogue() noexcept { return cat(); }

Result<std::size_t> find_object(std::string_view name) {
  const auto& c = cat();
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c[i].name == name) return i;
  }
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (std::find(c[i].aliases.begin(), c[i].aliases.end(), name) != c[i].aliases.end()) return i;
  }
  return make_error(ErrorCode::kNotFound, "unknown object '" + std::string(name) + "' (not in the sim catalogue)");
}

std::span<const std::string_view> paper_objects() noexcept { return kPaper; }

std::vector<std::string_view> similar_objects(std::string_view target) {
  struct Entry {
    std::string_view target;
    std::array<std::string_view, 3> similar;
  };
  static constexpr std::array<Entry, 9> kSimilar = {{
      {"brown block", {"orange block", "brown cylinder", "tan rectangular prism"}},
      {"bubble wrap", {"white paper", "white mug", "white tape"}},
      {"pink bottle", {"red bottle", "pink highlighter", "white mug"}},
      {"brown rectangular prism", {"tan rectangular prism", "brown block", "brown cylinder"}},
      {"yellow tape", {"orange tape", "white tape", "black and yellow screwdriver"}},
      {"letter T", {"letter L", "letter I", "red bottle"}},
      {"black and yellow screwdriver", {"black and red screwdriver", "wrench", "yellow tape"}},
      {"magenta marker", {"purple marker", "pink highlighter", "lime green marker"}},
      {"lime green scissors", {"green scissors", "lime green marker", "green apple"}},
  }};
  std::vector<std::string_view> out;
  for (const Entry& e : kSimilar) {
    if (e.target == target) {
      out.assign(e.similar.begin(), e.similar.end());
      return out;
    }
  }
  // Not a paper object: same category or same primary colour, in catalogue order.
  auto idx = find_object(target);
  if (!idx) return out;
  const ObjectSpec& t = cat()[*idx];
  for (const ObjectSpec& o : cat()) {
    if (o.name == t.name) continue;
    if (o.category == t.category || (!o.colours.empty() && !t.colours.empty() && o.colours[0] == t.colours[0]))
      out.push_back(o.name);
  }
  return out;
}

}  // namespace grasp::sim
