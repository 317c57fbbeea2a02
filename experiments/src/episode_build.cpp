// run_episode's first two stages: the backends (world, servo and camera twins, detector stand-ins,
// control config, task) and the firmware loop wired over them.
#include <cstdlib>
#include <cstring>

#include <nlohmann/json.hpp>

#include "episode_parts.hpp"
#include "grasp/experiments/calibrate.hpp"
#include "grasp/experiments/sim_config.hpp"
#include "grasp/planner/rule_compiler.hpp"

namespace grasp::experiments::detail {
namespace {

Result<sim::Scenario> make_scenario(const EpisodeSpec& spec) {
  if (spec.kind == EpisodeKind::kSort) return sim::sorting_scenario(spec.seed);
  if (spec.target.empty()) return make_error(ErrorCode::kInvalidArgument, "grasp-lift episode: target is empty");
  sim::ScenarioSpec ss;
  ss.level = spec.level;
  ss.target = spec.target;
  ss.seed = spec.seed;
  return sim::generate_scenario(ss);
}

// One target, never placed: the trial ends when LIFT completes.
Result<EpisodeTask> grasp_lift_task(const EpisodeSpec& spec, const sim::World& world, EpisodeResult& res) {
  auto found = world.find(spec.target);
  if (!found) return make_error(ErrorCode::kNotFound, "target '" + spec.target + "' is not in the scene");
  EpisodeTask t;
  t.target_index = static_cast<int>(*found);
  res.target = world.objects()[*found].spec->name;
  res.query = spec.query.empty() ? res.target : spec.query;
  t.queries.push_back(res.query);
  t.task.group_count = 1;
  t.task.groups[0].max_objects = 1;
  // Never reached: the trial ends when LIFT completes. A point above the table centre.
  t.task.groups[0].place_target = {0.30, 0.20, 0.30};
  return t;
}

// The instruction through the planner, as grasp-host sends it; the firmware's bridge turns it into
// place slots (max_objects 0 per group: until no more are seen, the robot does not know the count).
Result<EpisodeTask> sort_task(const EpisodeSpec& spec, const sim::World& world, const sim::WorldConfig& wcfg,
                              const PlaceCalibration* calibration, EpisodeResult& res) {
  res.query = spec.instruction;
  auto goal = planner::compile_instruction(spec.instruction, world.workspace_layout());
  if (!goal) return make_error(goal.error().code, "planning \"" + spec.instruction + "\": " + goal.error().message);
  res.goal = *goal;
  if (res.goal.groups.empty() || res.goal.groups.size() > control::kMaxGroups) {
    return make_error(ErrorCode::kInvalidArgument, "goal state has no (or too many) groups");
  }
  EpisodeTask t;
  if (calibration != nullptr) {
    t.calibration = calibration->shelf;
  } else {
    auto c = calibrate_in_sim(wcfg);
    if (!c) return c.error();
    t.calibration = c->calibration.shelf;
  }
  t.msg = proto::TaskMsg{0, res.goal};
  for (const auto& g : res.goal.groups) t.queries.push_back(g.query);
  return t;
}

// The FSM as the paper describes it: one search pose (the first station), approach until the
// box is close, grasp, lift. The centring tolerance stays: it equals the deadband here
// (control_config_for_sim), so ALIGN ends where the paper's deadband would end it.
void strip_fsm_extensions(control::FsmConfig& f) {
  f.search_station_count = 0;
  f.station_timeout_us = 0;
  f.verify_frames = 0;
  f.grasp_when_exhausted = true;
  f.max_object_attempts = 0;
  f.object_timeout_us = 0;
  f.approach_floor_enabled = false;
  f.orient_aspect = 0.0;
}

Result<control::ControlConfig> control_config(const EpisodeSpec& spec, const sim::WorldConfig& wcfg) {
  control::ControlConfig ccfg = control_config_for_sim(wcfg, spec.latency);
  ccfg.fsm.open_loop = spec.ablation.open_loop;
  if (spec.ablation.no_smoothing_no_deadband) {
    ccfg.controller.alpha = 0.0;
    ccfg.controller.deadband = 0.0;
  }
  ccfg.selection.strategy = spec.ablation.selection;
  ccfg.selection.lock_enabled = spec.ablation.target_lock;
  ccfg.fsm.latency_compensation = spec.ablation.latency_compensation;
  if (!spec.ablation.fsm_extensions) strip_fsm_extensions(ccfg.fsm);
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
  return ccfg;
}

Status make_detectors(const EpisodeSpec& spec, Backends& b, EpisodeResult& res) {
  SceneDetectorConfig dcfg = spec.detector;
  if (spec.noise_from_level) dcfg.noise_params = sim::DetectionNoiseParams::for_level(spec.level);
  auto detector = SceneDetector::create(dcfg, spec.seed);
  if (!detector) return detector.error();
  b.detector = std::move(*detector);
  res.detector = std::string(to_string(dcfg.mode));
  for (const auto& q : b.task.queries) {
    if (dcfg.mode == DetectorMode::kHybrid && b.detector->uses_oracle(q)) res.detector += " (oracle: " + q + ")";
  }
  auto shelf = SceneDetector::create(dcfg, spec.seed ^ 0x5348454C46ULL);
  if (!shelf) return shelf.error();
  b.shelf_detector = std::move(*shelf);
  return {};
}

void print_scene(const sim::World& world, int target_index) {
  for (std::size_t i = 0; i < world.objects().size(); ++i) {
    const auto& o = world.objects()[i];
    std::fprintf(stderr, "scene obj %zu %s at %.3f %.3f yaw %.0f%s\n", i, o.spec->name.c_str(), o.pose.t.x(),
                 o.pose.t.y(), o.yaw_rad * 57.29578, static_cast<int>(i) == target_index ? " (target)" : "");
  }
}

}  // namespace

int debug_level() {
  static const int level = [] {
    const char* v = std::getenv("GRASP_BENCH_DEBUG");
    if (v == nullptr) return 0;
    return std::string(v) == "2" ? 2 : 1;
  }();
  return level;
}

Status capture_image(sim::SimCamera& camera, image::RgbImage& image, std::vector<sim::GroundTruthBox>& gt) {
  auto f = camera.capture_now();
  if (!f) return f.error();
  // The twins deliver RGB24 at the world camera's own size (never configured otherwise here).
  image.resize(f->width, f->height);
  const std::size_t row = 3 * static_cast<std::size_t>(f->width);
  for (std::uint32_t v = 0; v < f->height; ++v) {
    std::memcpy(image.pixels.data() + v * row, f->planes[0] + static_cast<std::size_t>(v) * f->strides_bytes[0], row);
  }
  const auto truth = camera.ground_truth(*f);
  gt.assign(truth.begin(), truth.end());
  camera.release(*f);
  return {};
}

Result<Backends> build_backends(const EpisodeSpec& spec, const PlaceCalibration* calibration, EpisodeResult& res) {
  auto scenario = make_scenario(spec);
  if (!scenario) return scenario.error();
  // The arm starts at the FSM's search pose, as the firmware's home pose (sim_config.hpp).
  scenario->arm_start = search_start_pose();
  Backends b;
  b.world_config = experiment_world_config();
  b.world_config.physics = spec.physics;
  auto world = sim::World::create(b.world_config, *scenario);
  if (!world) return world.error();
  auto task = spec.kind == EpisodeKind::kGraspLift ? grasp_lift_task(spec, *world, res)
                                                   : sort_task(spec, *world, b.world_config, calibration, res);
  if (!task) return task.error();
  b.task = std::move(*task);
  if (b.task.target_index >= 0) b.target_start = world->objects()[static_cast<std::size_t>(b.task.target_index)].pose;
  if (debug_level() >= 2) print_scene(*world, b.task.target_index);
  b.world = std::make_shared<sim::SimWorld>(std::move(*world));

  auto ccfg = control_config(spec, b.world_config);
  if (!ccfg) return ccfg.error();
  b.control = *ccfg;
  if (auto s = make_detectors(spec, b, res); !s) return s.error();
  if (spec.kind == EpisodeKind::kSort) b.goal_boxes = perception::goal_boxes(res.goal);

  b.servo = std::make_unique<sim::SimServoOutput>(b.world);
  b.effector_camera = std::make_unique<sim::SimCamera>(b.world, CameraId::kEffector);
  b.shelf_camera = std::make_unique<sim::SimCamera>(b.world, CameraId::kShelf);
  for (sim::SimCamera* c : {b.effector_camera.get(), b.shelf_camera.get()}) {
    if (auto s = c->start(); !s) return s.error();
  }
  return b;
}

Result<std::unique_ptr<FirmwareLoop>> wire(Backends& b) {
  auto loop = FirmwareLoop::create(b.control, *b.servo, b.task.calibration);
  if (!loop) return loop.error();
  if ((*loop)->period_us() != kLoopPeriodUs) {
    return make_error(ErrorCode::kInternal, "the firmware loop's period is not the episode's 20 ms");
  }
  if (b.task.msg) {
    if (auto s = (*loop)->start_task(*b.task.msg); !s) return s.error();
  } else {
    (*loop)->start_task(b.task.task, b.task.queries);
  }
  return loop;
}

}  // namespace grasp::experiments::detail
