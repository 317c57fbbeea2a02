#include "grasp/sim/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "grasp/sim/objects.hpp"
#include "grasp/sim/rng.hpp"

namespace grasp::sim {

std::string_view to_string(Level l) noexcept {
  switch (l) {
    case Level::kEasy:
      return "easy";
    case Level::kMedium:
      return "medium";
    case Level::kHard:
      return "hard";
  }
  return "easy";
}

bool parse_level(std::string_view text, Level& out) noexcept {
  if (text == "easy")
    out = Level::kEasy;
  else if (text == "medium")
    out = Level::kMedium;
  else if (text == "hard")
    out = Level::kHard;
  else
    return false;
  return true;
}

JointState default_start_pose() {
  JointState q;
  q.gantry_x_m = 0.30;
  q.gantry_y_m = -0.06;
  q.gantry_z_m = 0.22;
  q.pitch_deg = 30.0;
  q.claw = 0.0;
  return q;
}

namespace {

// Table area objects are placed in (world frame, footprint centres).
constexpr double kXMin = 0.06, kXMax = 0.54, kYMin = 0.06, kYMax = 0.34;
// Where the effector camera starts, projected on the table (occluders go between it and the target).
constexpr double kCamX = 0.30, kCamY = 0.0;
// Clutter that is not a look-alike of anything in particular (hard level).
constexpr std::array<std::string_view, 8> kClutter = {"white mug", "metal can", "green apple", "cardboard box",
                                                      "blue cup",  "wrench",    "spoon",       "red bottle"};

struct Placed {
  double x, y, r;
};

double footprint_radius(const ObjectSpec& s) {
  const Eigen::Vector3d e = s.extents_m();
  return 0.5 * std::hypot(e.x(), e.y()) * 0.9;
}

bool fits(const std::vector<Placed>& placed, double x, double y, double r) {
  if (x < kXMin || x > kXMax || y < kYMin || y > kYMax) return false;
  return std::all_of(placed.begin(), placed.end(),
                     [&](const Placed& p) { return std::hypot(p.x - x, p.y - y) >= p.r + r + 0.004; });
}

// The table being laid out: what is placed (footprints and the scenario's objects), drawing from
// the scene's random stream in the order the calls are made.
class Layout {
 public:
  Layout(Scenario& sc, Rng& rng) : sc_(sc), rng_(rng) {}

  // The object's footprint radius, -1 when it does not fit at (x, y).
  Result<double> add(std::string_view name, double x, double y) {
    auto idx = find_object(name);
    if (!idx) return idx.error();
    const ObjectSpec& s = catalogue()[*idx];
    const double r = footprint_radius(s);
    if (!fits(placed_, x, y, r)) return -1.0;
    placed_.push_back({x, y, r});
    sc_.objects.push_back({s.name, x, y, rng_.uniform(0.0, 180.0)});
    return r;
  }

  // Rejection sampling in a disc around (cx, cy), a bounded number of tries.
  Result<bool> add_near(std::string_view name, double cx, double cy, double rmin, double rmax) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double a = rng_.uniform(0.0, 2.0 * 3.141592653589793);
      const double d = rng_.uniform(rmin, rmax);
      auto r = add(name, cx + d * std::cos(a), cy + d * std::sin(a));
      if (!r) return r.error();
      if (*r > 0.0) return true;
    }
    return false;
  }

  Result<bool> add_anywhere(std::string_view name) {
    for (int attempt = 0; attempt < 400; ++attempt) {
      // Two draws as two statements: as two arguments of one call their order is unspecified,
      // and GCC evaluated them right to left on x86-64 but left to right on aarch64, so the
      // same seed laid out a different table on the Pi. y first keeps the x86-64 layouts
      // (and the figures recorded with them).
      const double y = rng_.uniform(kYMin, kYMax);
      const double x = rng_.uniform(kXMin, kXMax);
      auto r = add(name, x, y);
      if (!r) return r.error();
      if (*r > 0.0) return true;
    }
    return false;
  }

 private:
  Scenario& sc_;
  Rng& rng_;
  std::vector<Placed> placed_;
};

// The target as placed: its centre, footprint radius and the unit vector toward the camera.
struct PlacedTarget {
  double x = 0.0, y = 0.0, r = 0.0;
  double ux = 0.0, uy = 0.0;
};

// The other objects of a medium or hard scene: look-alikes and clutter, without duplicates, the
// target or the spec's extras, tallest first (a tall object in front hides more).
std::vector<std::string_view> neighbour_candidates(const ScenarioSpec& spec, const std::string& target, Rng& rng) {
  auto similar = similar_objects(target);
  std::vector<std::string_view> pool;
  if (spec.level == Level::kMedium) {
    // 2-3 others: one or two look-alikes, one of which occludes.
    const int n_similar = 1 + static_cast<int>(rng.below(2));
    for (int i = 0; i < n_similar && i < static_cast<int>(similar.size()); ++i)
      pool.push_back(similar[static_cast<std::size_t>(i)]);
    pool.push_back(kClutter[rng.below(kClutter.size())]);
  } else if (spec.level == Level::kHard) {
    pool.assign(similar.begin(), similar.end());
    const int n_clutter = 2 + static_cast<int>(rng.below(3));
    for (int i = 0; i < n_clutter; ++i) pool.push_back(kClutter[rng.below(kClutter.size())]);
  }
  // Drop duplicates of names (and of the target); keep order.
  std::vector<std::string_view> uniq;
  for (auto n : pool)
    if (n != target && std::find(uniq.begin(), uniq.end(), n) == uniq.end() &&
        std::find(spec.extra.begin(), spec.extra.end(), n) == spec.extra.end())
      uniq.push_back(n);
  // Occluder slots go to the tallest candidates (a tall object in front hides more).
  auto height = [](std::string_view n) {
    auto i = find_object(n);
    return i ? catalogue()[*i].extents_m().z() : 0.0;
  };
  std::stable_sort(uniq.begin(), uniq.end(),
                   [&](std::string_view a, std::string_view b) { return height(a) > height(b); });
  return uniq;
}

// Tries to put `name` between the target and the camera (the occluders-th occluder so far).
Result<bool> place_occluder(Layout& layout, Rng& rng, const ScenarioSpec& spec, const PlacedTarget& t,
                            std::string_view name, int occluders) {
  auto idx2 = find_object(name);
  if (!idx2) return idx2.error();
  const double r = footprint_radius(catalogue()[*idx2]);
  bool ok = false;
  for (int attempt = 0; attempt < 60 && !ok; ++attempt) {
    const double gap = t.r + r + rng.uniform(0.003, 0.012);
    // Sideways offset as a fraction of the target's radius: medium hides one edge;
    // hard puts its first occluder straight in front and flanks it with the others.
    const double sign = rng.chance(0.5) ? 1.0 : -1.0;
    double side = 0.0;
    if (spec.level == Level::kMedium)
      side = sign * rng.uniform(0.4, 0.9) * t.r;
    else if (occluders == 0)
      side = rng.uniform(-0.3, 0.3) * t.r;
    else
      side = (occluders == 1 ? 1.0 : -1.0) * rng.uniform(0.7, 1.1) * (t.r + r);
    auto res = layout.add(name, t.x + t.ux * gap - t.uy * side, t.y + t.uy * gap + t.ux * side);
    if (!res) return res.error();
    ok = *res > 0.0;
  }
  return ok;
}

// The target, then its neighbours: occluders between it and the arm's start position, offset
// sideways so they hide part of it (medium) or most of it (hard); the rest near it, or anywhere.
Status place_target_scene(Layout& layout, Rng& rng, const ScenarioSpec& spec, Scenario& sc) {
  auto idx = find_object(spec.target);
  if (!idx) return idx.error();
  sc.target = catalogue()[*idx].name;
  PlacedTarget t;
  t.x = rng.uniform(0.22, 0.38);
  t.y = rng.uniform(0.15, 0.25);
  auto r = layout.add(sc.target, t.x, t.y);
  if (!r) return r.error();
  t.r = *r;

  const double dx = kCamX - t.x, dy = kCamY - t.y, dn = std::hypot(dx, dy);
  t.ux = dx / dn;  // toward the camera
  t.uy = dy / dn;
  const std::vector<std::string_view> uniq = neighbour_candidates(spec, sc.target, rng);
  const int n_occluders = spec.level == Level::kMedium ? 1 : spec.level == Level::kHard ? 3 : 0;
  int occluders = 0;
  for (auto name : uniq) {
    bool ok = false;
    if (occluders < n_occluders) {
      auto placed = place_occluder(layout, rng, spec, t, name, occluders);
      if (!placed) return placed.error();
      ok = *placed;
      if (ok) ++occluders;
    }
    if (!ok) {
      const double rmax = spec.level == Level::kHard ? 0.13 : 0.18;
      auto res = layout.add_near(name, t.x, t.y, t.r + 0.03, rmax);
      if (!res) return res.error();
      if (!*res) {
        auto any = layout.add_anywhere(name);
        if (!any) return any.error();
      }
    }
  }
  return Status::ok_status();
}

}  // namespace

Result<Scenario> generate_scenario(const ScenarioSpec& spec) {
  Scenario sc;
  sc.seed = spec.seed;
  sc.level = spec.level;
  sc.target = spec.target;
  sc.arm_start = default_start_pose();
  Rng rng = Rng(spec.seed).fork(0x5343454E45ULL);  // "SCENE"
  Layout layout(sc, rng);

  if (!spec.target.empty()) {
    const Status placed = place_target_scene(layout, rng, spec, sc);
    if (!placed.ok()) return placed.error();
  }
  for (const std::string& name : spec.extra) {
    auto res = layout.add_anywhere(name);
    if (!res) return res.error();
    if (!*res)
      return make_error(ErrorCode::kInvalidArgument, "scenario: no room on the table for '" + name + "' (" +
                                                         std::to_string(sc.objects.size()) + " objects placed)");
  }
  return sc;
}

Result<Scenario> sorting_scenario(std::uint64_t seed) {
  ScenarioSpec spec;
  spec.level = Level::kMedium;
  spec.seed = seed;
  spec.extra = {"blue cup", "blue block", "blue ball", "metal can", "wrench", "spoon", "pink bottle", "yellow tape"};
  return generate_scenario(spec);
}

}  // namespace grasp::sim
