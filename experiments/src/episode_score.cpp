// run_episode's last stage: the verdict against the simulator's ground truth.
#include <cstdio>

#include "episode_parts.hpp"
#include "grasp/experiments/sort_score.hpp"

namespace grasp::experiments::detail {
namespace {

using control::TaskState;

std::string outcome_of(const EpisodeResult& res, const RunEnd& end, const std::optional<sim::CaptureResult>& miss) {
  const bool lift_done = end.last_state == TaskState::kPlace;
  if (res.success) return "success";
  if (!lift_done && res.first_detection_s < 0.0) return "no detection";
  if (!lift_done && end.now_us >= end.limit_us) return "timeout";
  if (!lift_done) return "gave up";
  if (!res.detected) return "wrong object";
  if (!res.aligned) {
    return "misaligned (" + std::string(miss ? sim::to_string(*miss) : "no object near the jaws") + ")";
  }
  if (!res.grasped) return "grasp failed";
  return "dropped";
}

// What happened to the target physically (MuJoCo), for the failure's label.
struct Physical {
  bool knocked_over = false;  // tipped past 45 degrees, or pushed 3 cm, and not held at the end
  bool collided = false;      // the arm hit the table or the shelf
};

Physical physical_of(const Backends& b, const sim::World& w) {
  Physical p;
  const auto& o = w.objects()[static_cast<std::size_t>(b.task.target_index)];
  const double up = o.pose.R.col(2).dot(b.target_start.R.col(2));
  const Eigen::Vector3d moved = o.pose.t - b.target_start.t;
  const bool held = w.held_object() && static_cast<int>(*w.held_object()) == b.task.target_index;
  p.knocked_over = !held && (up < std::cos(sim::deg_to_rad(45.0)) || moved.head<2>().norm() > 0.03);
  p.collided = w.arm_scenery_contacts() > 0;
  return p;
}

// MuJoCo's labels name the physical cause; the kinematic ones stay those of the published runs.
std::string physical_outcome(const EpisodeResult& res, const RunEnd& end, const Physical& p,
                             const std::optional<sim::CaptureResult>& miss) {
  const bool lift_done = end.last_state == TaskState::kPlace;
  if (res.success) return "success";
  if (res.grasped && (end.slipped || lift_done)) return "slipped";
  if (!lift_done && res.first_detection_s < 0.0) return "no detection";
  if (lift_done && !res.detected) return "wrong object";
  if (p.knocked_over) return "knocked over";
  if (p.collided) return "collided";
  if (!lift_done && end.now_us >= end.limit_us) return "timeout";
  if (!lift_done && !res.grasped && !miss) return "gave up";
  if (!res.grasped) {
    return "never closed on it (" + std::string(miss ? sim::to_string(*miss) : "no object near the jaws") + ")";
  }
  return "slipped";
}

void print_world_events(const sim::World& w) {
  for (const auto& e : w.events()) {
    std::fprintf(stderr, "event t=%.1f kind=%d object=%d support=%s shelf=%d\n", static_cast<double>(e.time_us) * 1e-6,
                 static_cast<int>(e.kind), e.object, std::string(sim::to_string(e.support)).c_str(), e.shelf);
  }
  for (const auto& o : w.objects()) {
    std::fprintf(stderr, "object %s at %.3f %.3f %.3f support=%s shelf=%d\n", o.spec->name.c_str(), o.pose.t.x(),
                 o.pose.t.y(), o.pose.t.z(), std::string(sim::to_string(o.support)).c_str(), o.shelf);
  }
}

}  // namespace

Status judge_grasp_lift(Backends& b, const RunEnd& end, EpisodeResult& res) {
  const int target = b.task.target_index;
  // Grasp events since the last GRASP entry tell captured vs why not.
  std::optional<sim::CaptureResult> miss;
  Physical physical;
  b.world->with([&](const sim::World& w) {
    if (w.physics() == sim::Physics::kMujoco) physical = physical_of(b, w);
    if (debug_level() >= 1) print_world_events(w);
    const auto ev = w.events();
    for (std::size_t i = end.grasp_event_mark; i < ev.size(); ++i) {
      if (ev[i].kind == sim::GraspEvent::Kind::kCaptured && ev[i].object == target) res.grasped = true;
    }
    for (std::size_t i = end.grasp_event_mark; i < ev.size(); ++i) {
      if (ev[i].kind == sim::GraspEvent::Kind::kMissed && ev[i].object == target) {
        miss = ev[i].check.result;
        if (debug_level() >= 1) {
          std::fprintf(stderr, "miss offset %.3f %.3f %.3f width %.3f\n", ev[i].check.offset_m.x(),
                       ev[i].check.offset_m.y(), ev[i].check.offset_m.z(), ev[i].check.width_m);
        }
      }
    }
  });
  res.aligned =
      res.grasped || (miss && (*miss == sim::CaptureResult::kTooLarge || *miss == sim::CaptureResult::kTooThin));
  res.success = res.detected && res.grasped && res.lifted;
  const bool mujoco = b.world->with([](const sim::World& w) { return w.physics() == sim::Physics::kMujoco; });
  res.outcome = mujoco ? physical_outcome(res, end, physical, miss) : outcome_of(res, end, miss);
  return {};
}

Status judge_sort(Backends& b, const RunEnd& end, EpisodeResult& res) {
  // Ground truth: which objects belong to which group, where did they end up (sort_score.hpp,
  // the same scoring grasp-bench score applies to a daemon run).
  std::vector<ObjectFinal> finals;
  b.world->with([&](const sim::World& w) {
    if (debug_level() >= 1) print_world_events(w);
    sim::Renderer gt_renderer;
    const auto placed = w.placed_boxes(gt_renderer);
    for (const auto& o : w.objects()) {
      ObjectFinal f{o.spec->name, o.support, std::nullopt};
      for (const auto& [name, box] : placed) {
        if (name == o.spec->name) f.shelf_box = box;
      }
      finals.push_back(std::move(f));
    }
  });
  auto score = score_sort(res.goal, finals);
  if (!score) return score.error();
  res.objects_of_interest = score->objects_of_interest;
  res.placed_correctly = score->placed_correctly;
  res.misplaced = score->misplaced;
  // What the host sees: the final shelf view through the same detector.
  std::vector<sim::GroundTruthBox> gt;
  if (auto s = capture_image(*b.shelf_camera, res.final_shelf, gt); !s) return s;
  auto d = b.world->with(
      [&](const sim::World& w) { return b.shelf_detector->detect(res.final_shelf, gt, w, b.task.queries); });
  if (!d) return d.error();
  res.final_shelf_detections = d->detections;
  res.similarity_final = perception::goal_similarity(b.goal_boxes, res.final_shelf_detections).score;
  const auto pr = perception::check_placement(res.goal, res.final_shelf_detections);
  res.placement_check = pr.all_placed && pr.groups_without_detections.empty();
  res.success = score->success;
  res.outcome = res.success ? "success" : (end.now_us >= end.limit_us ? "timeout" : "incomplete");
  res.detected = res.placed_correctly > 0;
  return {};
}

}  // namespace grasp::experiments::detail
