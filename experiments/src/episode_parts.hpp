#pragma once
// run_episode's stages (private to experiments/src): build the backends, wire the firmware loop,
// run the stepping loop, judge (score). episode.cpp strings them together.
//
//   build   episode_build.cpp  the world (SimWorld), its servo and camera twins, the detector
//                              stand-ins, the control config and the task
//   wire    episode_build.cpp  FirmwareLoop (TaskBridge, ControlIo, ControlTick) over the servo
//                              twin, with the task started
//   run     episode_run.cpp    the emulated host and network on simulated time, one loop tick
//                              per 20 ms, and what the episode records per tick
//   judge   episode_score.cpp  the grasp-and-lift verdict or the sort's ground-truth score

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grasp/calib/homography.hpp"
#include "grasp/control/config.hpp"
#include "grasp/experiments/episode.hpp"
#include "grasp/experiments/firmware_loop.hpp"
#include "grasp/experiments/latency.hpp"
#include "grasp/experiments/scene_detector.hpp"
#include "grasp/perception/similarity.hpp"
#include "grasp/proto/messages.hpp"
#include "grasp/sim/sim_hal.hpp"

namespace grasp::experiments::detail {

// What the robot is told to do.
struct EpisodeTask {
  std::optional<proto::TaskMsg> msg;  // sort: the host's task, built into place slots by the bridge
  control::Task task;                 // grasp-and-lift: one target, built here
  std::vector<std::string> queries;   // grasp-and-lift: the target's query
  calib::ShelfCalibration calibration;
  int target_index = -1;  // grasp-and-lift: the target's index in the world's objects
};

struct Backends {
  sim::WorldConfig world_config;
  std::shared_ptr<sim::SimWorld> world;
  std::unique_ptr<sim::SimServoOutput> servo;
  std::unique_ptr<sim::SimCamera> effector_camera;
  std::unique_ptr<sim::SimCamera> shelf_camera;
  std::unique_ptr<SceneDetector> detector;
  std::unique_ptr<SceneDetector> shelf_detector;  // the shelf view is scored with the same detector
  control::ControlConfig control;
  EpisodeTask task;
  std::vector<perception::LabeledBox> goal_boxes;  // sort: the goal's boxes, for S
  sim::Pose target_start;                          // grasp-and-lift: the target's pose at the start
};

// Fills res's identity fields (target, query, goal, detector) on the way.
Result<Backends> build_backends(const EpisodeSpec& spec, const PlaceCalibration* calibration, EpisodeResult& res);
Result<std::unique_ptr<FirmwareLoop>> wire(Backends& b);

// What the run leaves for scoring.
struct RunEnd {
  std::int64_t now_us = 0;
  std::int64_t limit_us = 0;
  control::TaskState last_state = control::TaskState::kIdle;  // the last state the loop saw change to
  std::size_t grasp_event_mark = 0;                           // world events since the last GRASP entry
  bool slipped = false;                                       // MuJoCo: let go of the target during the hold after LIFT
  std::vector<double> rtt_ms, infer_ms, host_ms;
};
Result<RunEnd> run_loop(const EpisodeSpec& spec, Backends& b, FirmwareLoop& loop, EpisodeResult& res);

Status judge_grasp_lift(Backends& b, const RunEnd& end, EpisodeResult& res);
Status judge_sort(Backends& b, const RunEnd& end, EpisodeResult& res);

// A camera twin's frame now, as an Image with its ground truth (the frame is released).
Status capture_image(sim::SimCamera& camera, image::RgbImage& image, std::vector<sim::GroundTruthBox>& gt);

// The ground-truth object whose visible box best overlaps `box` (IoU), or -1.
int match_object(const Box& box, const std::vector<sim::GroundTruthBox>& gt);

// GRASP_BENCH_DEBUG's level: 0 off, 1 grasp-model events, 2 also one line per frame.
int debug_level();

}  // namespace grasp::experiments::detail
