// The embedded detector on the frames the daemon streams in `./grasp demo`: the DEFAULT sim world
// (wood-grain table) with the paper's sorting scene (sim::sorting_scenario: blue cup, blue block,
// blue ball, metal can, wrench, spoon, pink bottle, yellow tape) and the paper's two group queries,
// "blue objects" and "metal things". Checked against the renderer's ground-truth boxes (IoU):
//   - effector views from the sorting search stations (yaw -40/0/+40): every blue and every metal
//     object, where one view shows it whole, is found there;
//   - the shelf view with the objects put on the shelves (blue on top, metal below): the blue
//     objects and the can are found, and nothing is reported as metal off the metal objects;
//   - the experiments' grey table: the table itself is never reported as metal.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "grasp/perception/embedded_detector.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::perception {
namespace {

const std::vector<std::string> kQueries = {"blue objects", "metal things"};

bool is_blue(const sim::ObjectSpec& s) { return s.has_colour("blue"); }
bool is_metal(const sim::ObjectSpec& s) { return s.materials.size() == 1 && s.has_material("metal"); }

double iou(const Box& a, const Box& b) {
  const double ix = std::max(0.0, std::min(a.x_max(), b.x_max()) - std::max(a.x_min(), b.x_min()));
  const double iy = std::max(0.0, std::min(a.y_max(), b.y_max()) - std::max(a.y_min(), b.y_min()));
  const double inter = ix * iy;
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// Best IoU of a detection labelled `label` with `truth`.
double best_iou(const std::vector<Detection>& dets, const std::string& label, const Box& truth) {
  double best = 0.0;
  for (const auto& d : dets)
    if (d.label == label) best = std::max(best, iou(d.box, truth));
  return best;
}

bool touches_border(const Box& b) {
  constexpr double e = 0.004;
  return b.x_min() < e || b.y_min() < e || b.x_max() > 1 - e || b.y_max() > 1 - e;
}

class SortingFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    EmbeddedDetectorConfig cfg;
    cfg.on_warning = [this](std::string_view w) { warnings_.emplace_back(w); };
    cfg.on_note = [this](std::string_view n) { notes_.emplace_back(n); };
    cfg.note_once = std::make_shared<NoteOnce>();  // this test's own, not the process's
    det_ = EmbeddedDetector::create(cfg).value();
  }

  std::vector<Detection> detect(const image::RgbImage& frame) {
    auto d = det_->detect(frame, kQueries);
    EXPECT_TRUE(d.ok());
    return d.ok() ? std::move(d).value() : std::vector<Detection>{};
  }

  static sim::World world(std::uint64_t seed, const sim::WorldConfig& cfg) {
    auto sc = sim::sorting_scenario(seed);
    EXPECT_TRUE(sc.ok());
    auto w = sim::World::create(cfg, *sc);
    EXPECT_TRUE(w.ok());
    return std::move(w).value();
  }

  // The sorting search stations (experiments' sort_search_stations) at three yaws.
  static std::vector<sim::JointState> search_views() {
    std::vector<sim::JointState> out;
    const double stations[5][2] = {{0.30, 0.10}, {0.16, 0.10}, {0.44, 0.10}, {0.22, 0.20}, {0.38, 0.20}};
    for (const auto& s : stations) {
      for (double yaw : {-40.0, 0.0, 40.0}) {
        sim::JointState q;
        q.gantry_x_m = s[0];
        q.gantry_y_m = s[1];
        q.gantry_z_m = 0.30;
        q.pitch_deg = 55.0;
        q.yaw_deg = yaw;
        out.push_back(q);
      }
    }
    return out;
  }

  std::unique_ptr<EmbeddedDetector> det_;
  std::vector<std::string> warnings_, notes_;
};

TEST_F(SortingFrames, EveryBlueAndMetalObjectIsFoundFromTheSearchStationsOnTheWoodTable) {
  for (std::uint64_t seed : {1U, 2U}) {
    sim::World w = world(seed, sim::WorldConfig{});  // the daemon's world: wood-grain table
    sim::Renderer r;
    image::RgbImage frame;
    std::vector<sim::GroundTruthBox> gt;
    std::vector<double> best(w.objects().size(), -1.0);  // -1: never seen whole
    for (const auto& q : search_views()) {
      w.reset_arm(q);
      w.render(CameraId::kEffector, r, frame, &gt);
      const auto dets = detect(frame);
      for (const auto& g : gt) {
        const sim::ObjectSpec& s = *w.objects()[g.id].spec;
        if (!is_blue(s) && !is_metal(s)) continue;
        // Whole and inside the frame: what a detector must find.
        if (g.visible_fraction() < 0.95 || touches_border(g.visible_box) || g.visible_px < 1500) continue;
        best[g.id] = std::max(best[g.id], best_iou(dets, is_blue(s) ? kQueries[0] : kQueries[1], g.visible_box));
      }
    }
    int checked = 0;
    for (std::size_t i = 0; i < best.size(); ++i) {
      const sim::ObjectSpec& s = *w.objects()[i].spec;
      if (best[i] < 0) continue;
      ++checked;
      EXPECT_GE(best[i], 0.5) << "seed " << seed << ": " << s.name << " best IoU " << best[i];
    }
    EXPECT_GE(checked, 4) << "seed " << seed << ": too few objects seen whole to test";
  }
  EXPECT_TRUE(warnings_.empty());
}

TEST_F(SortingFrames, ShelfViewFindsThePlacedObjectsAndNoMetalOffTheMetalObjects) {
  const sim::WorldConfig cfg;
  sim::World w = world(1, cfg);
  // Put the objects on the shelves as a finished sort would: blue on the top shelf, the can on
  // the middle one, the wrench and spoon on the bottom one (spaced apart). The renderer draws the
  // world's own draw list with the objects moved, so nothing in the world is changed.
  std::vector<sim::DrawItem> items;
  w.draw_list(CameraId::kShelf, items);
  std::vector<Eigen::Vector3d> shift(w.objects().size(), Eigen::Vector3d::Zero());
  std::vector<bool> placed(w.objects().size(), false);
  double next_x[3] = {0.13, 0.20, 0.15};
  for (std::size_t i = 0; i < w.objects().size(); ++i) {
    const sim::ObjectSpec& s = *w.objects()[i].spec;
    int shelf = -1;
    if (is_blue(s))
      shelf = 0;
    else if (s.name == "metal can")
      shelf = 1;
    else if (is_metal(s))
      shelf = 2;
    if (shelf < 0) continue;
    const auto k = static_cast<std::size_t>(shelf);
    shift[i] = Eigen::Vector3d(next_x[k], 0.53, cfg.shelf.board_top_z(shelf)) - w.objects()[i].pose.t;
    next_x[k] += 0.15;
    placed[i] = true;
  }
  for (auto& it : items)
    if (it.id != sim::DrawItem::kStaticId && placed[it.id]) it.pose.t += shift[it.id];
  sim::Renderer r;
  image::RgbImage frame;
  std::vector<sim::GroundTruthBox> gt;
  r.render(items, w.camera(CameraId::kShelf), w.lighting(), w.frame_seed(CameraId::kShelf), frame, &gt);
  const auto dets = detect(frame);
  int blue = 0;
  for (const auto& g : gt) {
    const sim::ObjectSpec& s = *w.objects()[g.id].spec;
    if (!placed[g.id]) continue;
    if (is_blue(s)) {
      ++blue;
      EXPECT_GE(best_iou(dets, kQueries[0], g.visible_box), 0.5) << s.name << " on the top shelf";
    } else if (s.name == "metal can") {
      EXPECT_GE(best_iou(dets, kQueries[1], g.visible_box), 0.5) << "the can on the middle shelf";
    }
    // The wrench and spoon lying on a board are 1-2 px tall at the detector's 160 px working
    // width: below what it resolves, so they are not required here.
  }
  EXPECT_EQ(blue, 3);
  // Every "metal things" detection overlaps a metal object: the boards, the back wall, the
  // cabinet and the wall behind are the background, not metal.
  for (const auto& d : dets) {
    if (d.label != kQueries[1]) continue;
    double overlap = 0.0;
    for (const auto& g : gt)
      if (placed[g.id] && is_metal(*w.objects()[g.id].spec)) overlap = std::max(overlap, iou(d.box, g.visible_box));
    EXPECT_GT(overlap, 0.1) << "metal detection off the metal objects at [" << d.box.cx << "," << d.box.cy << ","
                            << d.box.w << "," << d.box.h << "]";
  }
  EXPECT_EQ(notes_.size(), 1U) << "the grey background guard says once that it rejected the shelf and wall";
}

// Point-in-convex-polygon (the table top's image outline), by the sign of the edge cross products.
bool inside(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  int sign = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
    const double c = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
    const int s = c > 0 ? 1 : (c < 0 ? -1 : 0);
    if (s == 0) continue;
    if (sign == 0)
      sign = s;
    else if (s != sign)
      return false;
  }
  return true;
}

TEST_F(SortingFrames, GreyTableIsNeverReportedAsMetal) {
  sim::WorldConfig cfg;
  cfg.table_colour = {150, 152, 150};  // the experiments' neutral table
  cfg.table_texture = sim::Texture::kPlain;
  sim::World w = world(3, cfg);
  // Nothing on the table: every object moved far off it.
  for (std::size_t i = 0; i < w.objects().size(); ++i) ASSERT_TRUE(w.place_object(i, 5.0, 5.0, 0.0).ok());
  sim::Renderer r;
  image::RgbImage frame;
  int views_with_table = 0;
  for (const auto& q : search_views()) {
    w.reset_arm(q);
    w.render(CameraId::kEffector, r, frame);
    // The table top's outline in this view (all four corners are in front of the camera).
    const sim::CameraModel cam = w.camera(CameraId::kEffector);
    std::vector<Eigen::Vector2d> table;
    for (const auto& c : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.6, 0, 0), Eigen::Vector3d(0.6, 0.4, 0),
                          Eigen::Vector3d(0, 0.4, 0)}) {
      Eigen::Vector2d px;
      ASSERT_TRUE(cam.project(c, px));
      table.emplace_back(px.x() / frame.width, px.y() / frame.height);
    }
    ++views_with_table;
    for (const auto& d : detect(frame)) {
      if (d.label != kQueries[1]) continue;
      // Past the table's edge (floor, cabinet) is not the table; see the README's limits.
      EXPECT_FALSE(inside(table, {d.box.cx, d.box.cy}))
          << "grey table reported as metal at [" << d.box.cx << "," << d.box.cy << "," << d.box.w << "," << d.box.h
          << "] from x=" << q.gantry_x_m << " y=" << q.gantry_y_m << " yaw=" << q.yaw_deg;
    }
  }
  EXPECT_EQ(views_with_table, 15);
}

}  // namespace
}  // namespace grasp::perception
