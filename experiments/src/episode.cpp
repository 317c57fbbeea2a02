#include "grasp/experiments/episode.hpp"

#include "grasp/link/bridge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>
#include <memory>
#include <numeric>

#include <nlohmann/json.hpp>
#include "grasp/control/config.hpp"
#include "grasp/control/task_controller.hpp"
#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/ground_truth.hpp"
#include "grasp/experiments/sim_config.hpp"
#include "grasp/experiments/sort_score.hpp"
#include "grasp/experiments/stats.hpp"
#include "grasp/link/bridge.hpp"
#include "grasp/perception/similarity.hpp"
#include "grasp/planner/rule_compiler.hpp"

namespace grasp::experiments {
namespace {

using control::TaskState;

Ablation make_ablation(std::string name) {
  Ablation a;
  a.name = std::move(name);
  a.target_lock = false;           // the paper's system had no lock; only our full system keeps it
  a.latency_compensation = false;  // nor latency compensation
  return a;
}

// One frame the host took, with what it will reply and when.
struct InFlight {
  Ticket ticket;
  CameraId camera = CameraId::kEffector;
  std::vector<Detection> detections;
  std::vector<sim::GroundTruthBox> gt;
  image::RgbImage image;  // only when recording
  double similarity = 0.0;
};

std::uint64_t fold(std::uint64_t h, std::uint64_t v) noexcept {
  h ^= v + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
  return h;
}

// The ground-truth object whose visible box best overlaps `box` (IoU), or -1.
int match_object(const Box& box, const std::vector<sim::GroundTruthBox>& gt) {
  int best = -1;
  double best_iou = 0.05;
  for (const auto& g : gt) {
    const double v = perception::iou(box, g.visible_box);
    if (v > best_iou) {
      best_iou = v;
      best = g.id;
    }
  }
  return best;
}

std::string level_name(sim::Level l) { return std::string(sim::to_string(l)); }

}  // namespace

Ablation ablation_full() {
  Ablation a;
  a.name = "full";
  return a;
}
Ablation ablation_open_loop() {
  Ablation a = make_ablation("open_loop");
  a.open_loop = true;
  return a;
}
Ablation ablation_no_smoothing_deadband() {
  Ablation a = make_ablation("no_smoothing_deadband");
  a.no_smoothing_no_deadband = true;
  return a;
}
Ablation ablation_random_selection() {
  Ablation a = make_ablation("random_selection");
  a.selection = control::SelectionStrategy::kRandom;
  return a;
}
Ablation ablation_first_selection() {
  Ablation a = make_ablation("first_selection");
  a.selection = control::SelectionStrategy::kFirst;
  return a;
}

Result<EpisodeResult> run_episode(const EpisodeSpec& spec, const PlaceCalibration* calibration) {
  const auto wall0 = std::chrono::steady_clock::now();
  EpisodeResult res;
  res.seed = spec.seed;
  res.level = level_name(spec.level);
  res.config = spec.ablation.name;

  // --- scene ---
  Result<sim::Scenario> scenario = make_error(ErrorCode::kInternal, "unset");
  if (spec.kind == EpisodeKind::kGraspLift) {
    if (spec.target.empty()) return make_error(ErrorCode::kInvalidArgument, "grasp-lift episode: target is empty");
    sim::ScenarioSpec ss;
    ss.level = spec.level;
    ss.target = spec.target;
    ss.seed = spec.seed;
    scenario = sim::generate_scenario(ss);
  } else {
    scenario = sim::sorting_scenario(spec.seed);
  }
  if (!scenario) return scenario.error();
  // The arm starts at the FSM's search pose, as the firmware's home pose (sim_config.hpp).
  scenario->arm_start = search_start_pose();
  sim::WorldConfig wcfg = experiment_world_config();
  auto world_r = sim::World::create(wcfg, *scenario);
  if (!world_r) return world_r.error();
  sim::World& world = *world_r;

  // --- task ---
  std::vector<std::string> queries;
  control::Task task;
  int target_index = -1;
  if (spec.kind == EpisodeKind::kGraspLift) {
    auto found = world.find(spec.target);
    if (!found) return make_error(ErrorCode::kNotFound, "target '" + spec.target + "' is not in the scene");
    target_index = static_cast<int>(*found);
    res.target = world.objects()[*found].spec->name;
    res.query = spec.query.empty() ? res.target : spec.query;
    queries.push_back(res.query);
    task.group_count = 1;
    task.groups[0].max_objects = 1;
    // Never reached: the trial ends when LIFT completes. A point above the table centre.
    task.groups[0].place_target = {0.30, 0.20, 0.30};
  } else {
    res.query = spec.instruction;
    auto goal = planner::compile_instruction(spec.instruction, world.workspace_layout());
    if (!goal) return make_error(goal.error().code, "planning \"" + spec.instruction + "\": " + goal.error().message);
    res.goal = *goal;
    if (res.goal.groups.empty() || res.goal.groups.size() > control::kMaxGroups) {
      return make_error(ErrorCode::kInvalidArgument, "goal state has no (or too many) groups");
    }
    PlaceCalibration local;
    if (calibration == nullptr) {
      auto c = calibrate_in_sim(wcfg);
      if (!c) return c.error();
      local = c->calibration;
      calibration = &local;
    }
    // The firmware's own task bridge: the same place slots as grasp-fw computes over the link.
    link::TaskBridge bridge(calibration->shelf);
    auto t = bridge.set_task(proto::TaskMsg{0, res.goal});
    if (!t) return t.error();
    task = *t;  // max_objects 0 per group: until no more are seen (the robot does not know the count)
    queries = bridge.queries();
  }

  // --- control (the real firmware code) ---
  control::ControlConfig ccfg = control_config_for_sim(wcfg, spec.latency);
  ccfg.fsm.open_loop = spec.ablation.open_loop;
  if (spec.ablation.no_smoothing_no_deadband) {
    ccfg.controller.alpha = 0.0;
    ccfg.controller.deadband = 0.0;
  }
  ccfg.selection.strategy = spec.ablation.selection;
  ccfg.selection.lock_enabled = spec.ablation.target_lock;
  ccfg.fsm.latency_compensation = spec.ablation.latency_compensation;
  ccfg.selection.seed = spec.seed * 2654435761ULL + 17;
  // GRASP_BENCH_CONTROL_PATCH: a JSON merge patch over the control config (what-if runs without
  // a rebuild, e.g. '{"fsm":{"align_tolerance":0.06}}'); validated by the firmware's parser.
  if (const char* patch = std::getenv("GRASP_BENCH_CONTROL_PATCH")) {
    nlohmann::json j = control::to_json(ccfg);
    const nlohmann::json p = nlohmann::json::parse(patch, nullptr, /*allow_exceptions=*/false);
    if (p.is_discarded()) return make_error(ErrorCode::kInvalidArgument, "GRASP_BENCH_CONTROL_PATCH: not JSON");
    j.merge_patch(p);
    auto parsed = control::parse_control_config(j);
    if (!parsed) return parsed.error();
    ccfg = *parsed;
  }
  control::TaskController ctl(ccfg);

  // --- host side ---
  SceneDetectorConfig dcfg = spec.detector;
  if (spec.noise_from_level) dcfg.noise_params = sim::DetectionNoiseParams::for_level(spec.level);
  auto detector_r = SceneDetector::create(dcfg, spec.seed);
  if (!detector_r) return detector_r.error();
  SceneDetector& detector = **detector_r;
  res.detector = std::string(to_string(dcfg.mode));
  for (const auto& q : queries) {
    if (dcfg.mode == DetectorMode::kHybrid && detector.uses_oracle(q)) res.detector += " (oracle: " + q + ")";
  }
  SceneDetectorConfig shelf_cfg = dcfg;  // the shelf view is scored with the same detector
  auto shelf_detector_r = SceneDetector::create(shelf_cfg, spec.seed ^ 0x5348454C46ULL);
  if (!shelf_detector_r) return shelf_detector_r.error();
  SceneDetector& shelf_detector = **shelf_detector_r;
  HostPipeline effector_pipe(spec.latency, spec.seed);
  HostPipeline shelf_pipe(spec.latency, spec.seed ^ 0xABCDEFULL);
  const auto shelf_period_us = static_cast<std::int64_t>(spec.shelf_period_s * 1e6);
  std::int64_t next_shelf_us = shelf_period_us;
  const std::vector<perception::LabeledBox> goal_boxes =
      spec.kind == EpisodeKind::kSort ? perception::goal_boxes(res.goal) : std::vector<perception::LabeledBox>{};

  sim::Renderer renderer;
  sim::Renderer shelf_renderer;
  image::RgbImage frame;
  std::vector<sim::GroundTruthBox> gt;
  std::deque<InFlight> in_flight;

  control::TickInput in;
  in.link_up = true;
  std::vector<sim::GroundTruthBox> current_gt;  // ground truth of the frame the loop is acting on
  std::vector<Detection> current_dets;
  image::RgbImage current_image;
  std::vector<double> rtt_ms, infer_ms, host_ms;
  double latest_s = -1.0;

  if (!ctl.start(task, 0)) return make_error(ErrorCode::kInternal, "TaskController refused the task");
  if (std::getenv("GRASP_BENCH_DEBUG") && std::string(std::getenv("GRASP_BENCH_DEBUG")) == "2") {
    for (std::size_t i = 0; i < world.objects().size(); ++i) {
      const auto& o = world.objects()[i];
      std::fprintf(stderr, "scene obj %zu %s at %.3f %.3f yaw %.0f%s\n", i, o.spec->name.c_str(), o.pose.t.x(),
                   o.pose.t.y(), o.yaw_rad * 57.29578, static_cast<int>(i) == target_index ? " (target)" : "");
    }
  }

  const auto limit_us = static_cast<std::int64_t>(spec.time_limit_s * 1e6);
  TaskState prev_state = TaskState::kIdle;
  std::string prev_target;
  int last_target_object = -1;
  std::uint64_t hash = 0xCBF29CE484222325ULL;
  bool stop = false;
  std::int64_t now = 0;
  std::size_t grasp_event_mark = 0;

  auto progress = [&](const control::TickOutput& out) {
    if (!spec.on_progress) return;
    Progress p;
    p.t_s = static_cast<double>(now) * 1e-6;
    p.state = std::string(control::to_string(out.state));
    if (out.has_target && out.target.group < queries.size()) {
      p.target = queries[out.target.group];
      p.target_logit = out.target.logit;
    }
    p.similarity = latest_s;
    p.placed = out.placed_total;
    spec.on_progress(p);
  };
  auto keep_frame = [&](const std::string& label, const control::TickOutput& out) {
    if (!spec.record_frames || current_image.width == 0) return;
    if (res.key_frames.size() >= 19) return;  // a 4 x 5 contact sheet with the final shelf view
    KeyFrame k;
    k.label = label;
    k.t_s = static_cast<double>(now) * 1e-6;
    k.image = current_image;
    k.detections = current_dets;
    k.has_target = out.has_target;
    k.target = out.target.box;
    k.state = std::string(control::to_string(out.state));
    res.key_frames.push_back(std::move(k));
  };

  while (!stop && now < limit_us) {
    now += kLoopPeriodUs;
    world.step(kLoopPeriodUs);

    // Pi -> host: the frames the host will actually process.
    if (effector_pipe.capture_due(now)) {
      world.render(CameraId::kEffector, renderer, frame, &gt);
      auto d = detector.detect(frame, gt, world, queries);
      if (!d) return d.error();
      InFlight f;
      f.ticket = effector_pipe.on_capture(now, d->host_ms);
      f.detections = std::move(d->detections);
      f.gt = gt;
      if (spec.record_frames) f.image = frame;
      host_ms.push_back(d->host_ms);
      in_flight.push_back(std::move(f));
    }
    if (spec.kind == EpisodeKind::kSort && now >= next_shelf_us && shelf_pipe.capture_due(now)) {
      next_shelf_us = now + shelf_period_us;
      world.render(CameraId::kShelf, shelf_renderer, frame, &gt);
      auto d = shelf_detector.detect(frame, gt, world, queries);
      if (!d) return d.error();
      InFlight f;
      f.camera = CameraId::kShelf;
      f.ticket = shelf_pipe.on_capture(now, d->host_ms);
      f.similarity = perception::goal_similarity(goal_boxes, d->detections).score;
      f.detections = std::move(d->detections);
      in_flight.push_back(std::move(f));
      ++res.shelf_frames;
    }
    // Host -> Pi: replies that have arrived (latest wins, as in the link's mailbox).
    for (auto it = in_flight.begin(); it != in_flight.end();) {
      if (it->ticket.reply_us > now) {
        ++it;
        continue;
      }
      if (it->camera == CameraId::kShelf) {
        in.has_similarity = true;
        in.similarity = it->similarity;
        in.similarity_us = it->ticket.capture_us;
        latest_s = it->similarity;
      } else if (it->ticket.capture_us > in.detections.capture_us) {
        in.detections.clear();
        in.detections.capture_us = it->ticket.capture_us;
        for (const auto& det : it->detections) {
          const auto q = std::find(queries.begin(), queries.end(), det.label);
          if (q == queries.end()) continue;
          control::Observation o;
          o.group = static_cast<std::uint8_t>(q - queries.begin());
          o.box = det.box;
          o.logit = det.logit;
          in.detections.push(o);
        }
        rtt_ms.push_back(it->ticket.round_trip_ms());
        infer_ms.push_back(it->ticket.inference_ms);
        ++res.frames;
        current_gt = std::move(it->gt);
        current_dets = it->detections;
        current_image = std::move(it->image);
      }
      it = in_flight.erase(it);
    }

    in.now_us = now;
    const control::TickOutput out = ctl.step(in);
    res.placed_by_fsm = out.placed_total;
    std::array<std::uint16_t, control::kMaxActuators> pulses{};
    for (std::uint32_t i = 0; i < out.actuator_count; ++i) {
      pulses[i] = static_cast<std::uint16_t>(std::lround(out.pulses_us[i]));
    }
    world.arm().command_pulses_us(std::span<const std::uint16_t>(pulses.data(), out.actuator_count));
    hash = fold(hash, world.state_hash());

    // --- bookkeeping ---
    if (spec.on_frame && out.has(control::kFlagNewFrame)) {
      KeyFrame k;
      k.label = "frame";
      k.t_s = static_cast<double>(now) * 1e-6;
      k.image = current_image;
      k.detections = current_dets;
      k.has_target = out.has_target;
      k.target = out.target.box;
      k.state = std::string(control::to_string(out.state));
      spec.on_frame(k);
    }
    static const bool kDebugEveryFrame =
        std::getenv("GRASP_BENCH_DEBUG") && std::string(std::getenv("GRASP_BENCH_DEBUG")) == "2";
    if (kDebugEveryFrame && out.has(control::kFlagNewFrame)) {
      std::fprintf(
          stderr,
          "t=%.1f %-8s yaw %.1f pitch %.1f z %.3f tgt=%d e=(%.3f,%.3f) d=(%.1f,%.1f) box %.2f,%.2f %.2fx%.2f n=%u\n",
          static_cast<double>(now) * 1e-6, std::string(control::to_string(out.state)).c_str(), out.joints[0],
          out.joints[1], out.joints[5], out.has_target ? 1 : 0, out.increment.ex, out.increment.ey,
          out.increment.d_yaw_deg, out.increment.d_pitch_deg, out.target.box.cx, out.target.box.cy, out.target.box.w,
          out.target.box.h, in.detections.count);
      if (spec.kind == EpisodeKind::kGraspLift && target_index >= 0) {
        // Ground truth: what the jaws would do with the target if they closed now, and which
        // object the controller's box is on.
        const auto& o = world.objects()[static_cast<std::size_t>(target_index)];
        const auto chk =
            sim::check_capture(wcfg.arm.geometry, world.claw(), *o.spec, o.pose, wcfg.arm.geometry.max_opening_m);
        const int on = out.has_target ? match_object(out.target.box, current_gt) : -1;
        std::fprintf(stderr,
                     "    gt: target d=(%.3f,%.3f,%.3f) width %.3f -> %s; box on obj %d%s roll %.1f obj_yaw %.0f\n",
                     chk.offset_m.x(), chk.offset_m.y(), chk.offset_m.z(), chk.width_m,
                     std::string(sim::to_string(chk.result)).c_str(), on, on == target_index ? " (target)" : "",
                     out.joints[2], o.yaw_rad * 57.29578);
      }
    }
    if (std::getenv("GRASP_BENCH_DEBUG") && out.has(control::kFlagNewFrame) &&
        (out.state == TaskState::kLift || out.state == TaskState::kGrasp || prev_state == TaskState::kLift)) {
      std::fprintf(stderr, "t=%.1f %s target %.2f,%.2f %.2fx%.2f:", static_cast<double>(now) * 1e-6,
                   std::string(control::to_string(out.state)).c_str(), out.target.box.cx, out.target.box.cy,
                   out.target.box.w, out.target.box.h);
      for (std::uint32_t i = 0; i < in.detections.count; ++i) {
        const auto& o = in.detections.items[i];
        std::fprintf(stderr, " [g%d %.2f,%.2f %.2fx%.2f %.2f]", o.group, o.box.cx, o.box.cy, o.box.w, o.box.h, o.logit);
      }
      std::fprintf(stderr, "\n");
    }
    if (out.has(control::kFlagNewFrame) && out.has_target) {
      last_target_object = match_object(out.target.box, current_gt);
      if (res.first_detection_s < 0.0) {
        res.first_detection_s = static_cast<double>(now) * 1e-6;
        keep_frame("first detection", out);
      }
    }
    const std::string target_label =
        out.has_target && out.target.group < queries.size() ? queries[out.target.group] : std::string();
    if (out.state != prev_state || target_label != prev_target) progress(out);
    if (out.state != prev_state) {
      if (prev_state == TaskState::kAlign && out.state == TaskState::kApproach && res.aligned_s < 0.0) {
        res.aligned_s = static_cast<double>(now) * 1e-6;
      }
      if (out.state == TaskState::kAlign || out.state == TaskState::kGrasp || out.state == TaskState::kRelease) {
        keep_frame(std::string(control::to_string(out.state)), out);
      }
      if (out.state == TaskState::kGrasp && spec.kind == EpisodeKind::kGraspLift) {
        res.detected = last_target_object == target_index;
        grasp_event_mark = world.events().size();
      }
      if (spec.kind == EpisodeKind::kGraspLift && out.state == TaskState::kPlace) {
        // LIFT completed: the trial's verdict.
        const auto held = world.held_object();
        res.lifted = held && static_cast<int>(*held) == target_index;
        stop = true;
      }
      prev_state = out.state;
    }
    if (out.state == TaskState::kDone || out.state == TaskState::kFault) stop = true;
    prev_target = target_label;
  }
  res.total_s = static_cast<double>(now) * 1e-6;
  res.final_state = std::string(control::to_string(ctl.state()));
  res.trajectory_hash = hash;

  if (spec.kind == EpisodeKind::kGraspLift) {
    // Grasp events since the last GRASP entry tell captured vs why not.
    const auto ev = world.events();
    for (std::size_t i = grasp_event_mark; i < ev.size(); ++i) {
      if (ev[i].kind == sim::GraspEvent::Kind::kCaptured && ev[i].object == target_index) res.grasped = true;
    }
    std::optional<sim::CaptureResult> miss;
    for (std::size_t i = grasp_event_mark; i < ev.size(); ++i) {
      if (ev[i].kind == sim::GraspEvent::Kind::kMissed && ev[i].object == target_index) {
        miss = ev[i].check.result;
        if (std::getenv("GRASP_BENCH_DEBUG"))
          std::fprintf(stderr, "miss offset %.3f %.3f %.3f width %.3f\n", ev[i].check.offset_m.x(),
                       ev[i].check.offset_m.y(), ev[i].check.offset_m.z(), ev[i].check.width_m);
      }
    }
    res.aligned =
        res.grasped || (miss && (*miss == sim::CaptureResult::kTooLarge || *miss == sim::CaptureResult::kTooThin));
    res.success = res.detected && res.grasped && res.lifted;
    if (res.success)
      res.outcome = "success";
    else if (prev_state != TaskState::kPlace && res.first_detection_s < 0.0)
      res.outcome = "no detection";
    else if (prev_state != TaskState::kPlace && now >= limit_us)
      res.outcome = "timeout";
    else if (prev_state != TaskState::kPlace)
      res.outcome = "gave up";
    else if (!res.detected)
      res.outcome = "wrong object";
    else if (!res.aligned)
      res.outcome = "misaligned (" + std::string(miss ? sim::to_string(*miss) : "no object near the jaws") + ")";
    else if (!res.grasped)
      res.outcome = "grasp failed";
    else
      res.outcome = "dropped";
  } else {
    if (std::getenv("GRASP_BENCH_DEBUG")) {
      for (const auto& e : world.events()) {
        std::fprintf(stderr, "event t=%.1f kind=%d object=%d support=%s shelf=%d\n",
                     static_cast<double>(e.time_us) * 1e-6, static_cast<int>(e.kind), e.object,
                     std::string(sim::to_string(e.support)).c_str(), e.shelf);
      }
      for (const auto& o : world.objects()) {
        std::fprintf(stderr, "object %s at %.3f %.3f %.3f support=%s shelf=%d\n", o.spec->name.c_str(), o.pose.t.x(),
                     o.pose.t.y(), o.pose.t.z(), std::string(sim::to_string(o.support)).c_str(), o.shelf);
      }
    }
    // Ground truth: which objects belong to which group, where did they end up (sort_score.hpp,
    // the same scoring grasp-bench score applies to a daemon run).
    sim::Renderer gt_renderer;
    const auto placed = world.placed_boxes(gt_renderer);
    std::vector<ObjectFinal> finals;
    for (const auto& o : world.objects()) {
      ObjectFinal f{o.spec->name, o.support, std::nullopt};
      for (const auto& [name, box] : placed) {
        if (name == o.spec->name) f.shelf_box = box;
      }
      finals.push_back(std::move(f));
    }
    auto score = score_sort(res.goal, finals);
    if (!score) return score.error();
    res.objects_of_interest = score->objects_of_interest;
    res.placed_correctly = score->placed_correctly;
    res.misplaced = score->misplaced;
    // What the host sees: the final shelf view through the same detector.
    world.render(CameraId::kShelf, shelf_renderer, res.final_shelf, &gt);
    auto d = shelf_detector.detect(res.final_shelf, gt, world, queries);
    if (!d) return d.error();
    res.final_shelf_detections = d->detections;
    res.similarity_final = perception::goal_similarity(goal_boxes, res.final_shelf_detections).score;
    const auto pr = perception::check_placement(res.goal, res.final_shelf_detections);
    res.placement_check = pr.all_placed && pr.groups_without_detections.empty();
    res.success = score->success;
    res.outcome = res.success ? "success" : (now >= limit_us ? "timeout" : "incomplete");
    res.detected = res.placed_correctly > 0;
  }
  res.network_mean_s = mean(rtt_ms) / 1000.0;
  res.inference_p95_s = percentile(infer_ms, 0.95) / 1000.0;
  res.inference_mean_s = mean(infer_ms) / 1000.0;
  res.host_ms_mean = mean(host_ms);
  res.host_ms_p95 = percentile(host_ms, 0.95);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace grasp::experiments
