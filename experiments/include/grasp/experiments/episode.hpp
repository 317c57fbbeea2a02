#pragma once
// The in-process lockstep episode runner: one simulated World, grasp-fw's own control loop
// (app::ControlTick over the sim's servo twin, firmware_loop.hpp) ticking at 50 Hz on the sim
// clock, and the host side (scene_detector.hpp) on the frames of the camera twins, with detections delayed by the
// emulated network + inference latency (latency.hpp). Everything is drawn from the spec's seed, so the same spec gives
// the same EpisodeResult (minus the measured wall-clock fields), and a 60 s episode runs in well under a second.
//
// Two kinds of episode:
//   kGraspLift  the paper's Table I/II trial: one target object; success = correct detection,
//               then alignment, then grasp-and-lift (the episode ends when LIFT completes);
//   kSort       full sorting (the paper's future work): an instruction is compiled into a goal
//               state, every group gets a place target through the shelf homography, and the
//               task runs until the FSM says DONE; placement is verified with the goal
//               similarity S and the per-object placement check on the shelf view, and scored
//               against ground truth.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grasp/calib/homography.hpp"
#include "grasp/control/config.hpp"
#include "grasp/experiments/latency.hpp"
#include "grasp/experiments/scene_detector.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/sim/render.hpp"
#include "grasp/sim/scenario.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {

enum class EpisodeKind : std::uint8_t { kGraspLift, kSort };

// The paper's Table II configurations, as overrides of the control config.
struct Ablation {
  std::string name = "full";
  bool open_loop = false;                 // adjust once, then approach and grasp
  bool no_smoothing_no_deadband = false;  // alpha = 0, deadband = 0
  control::SelectionStrategy selection = control::SelectionStrategy::kHighestLogit;
  bool target_lock = true;  // our hysteresis lock (extension); off for the paper's rows
  bool latency_compensation =
      true;  // increments applied to the pose at capture time (extension); off for the paper's rows
  // None of our FSM extensions either (the paper's own system): one search station, no
  // station timeout, no missed-grasp check, grasp where the approach bottoms out, no object
  // memory, no work-surface stop, no quarter turn. The Table II rows keep them (they ablate one
  // component of our system each); Table I's "paper system" row turns them off.
  bool fsm_extensions = true;
};
Ablation ablation_full();
Ablation ablation_open_loop();
Ablation ablation_no_smoothing_deadband();
Ablation ablation_random_selection();
Ablation ablation_first_selection();
// The paper's own system: highest logit, no lock, no latency compensation, no FSM extensions.
Ablation ablation_paper_system();

inline constexpr const char* kPaperInstruction =
    "Place all the blue objects on the top shelf and the metal things on the bottom two shelves";

struct Progress {
  double t_s = 0.0;
  std::string state;
  std::string target;  // label of the current target ("" when none)
  double target_logit = 0.0;
  double similarity = -1.0;  // latest S, -1 before the first shelf reply
  std::uint32_t placed = 0;
};

// A frame worth showing (the demo's contact sheet): the frame, what the detector said, and the
// target the controller chose.
struct KeyFrame {
  std::string label;  // why it was kept: "first detection", "ALIGN", "GRASP", ...
  double t_s = 0.0;
  CameraId camera = CameraId::kEffector;
  image::RgbImage image;
  std::vector<Detection> detections;
  bool has_target = false;
  Box target;
  std::string state;
};

struct EpisodeSpec {
  EpisodeKind kind = EpisodeKind::kGraspLift;
  std::uint64_t seed = 1;
  sim::Level level = sim::Level::kEasy;
  std::string target;                           // kGraspLift: catalogue name of the object to grasp
  std::string query;                            // kGraspLift: detector query; "" = the target's name, as in the paper
  std::string instruction = kPaperInstruction;  // kSort
  Ablation ablation;
  LatencyConfig latency = paper_latency();
  SceneDetectorConfig detector;
  bool noise_from_level = true;  // detector.noise_params = DetectionNoiseParams::for_level(level)
  double time_limit_s = 240.0;   // simulated
  // The world's physics (sim/physics.hpp). On MuJoCo a grasp-and-lift trial succeeds as the paper
  // defines it: LIFT done, the target is up by lift_min_m over where it rested and stays squeezed
  // by both fingers for hold_s more, or until the FSM opens the claw at its place target if that
  // comes first (the arm carries on toward the shelf meanwhile). The kinematic
  // engine's verdict stays "held when LIFT completes" (the published figures).
  sim::Physics physics = sim::Physics::kKinematic;
  double lift_min_m = 0.03;
  double hold_s = 2.0;
  double shelf_period_s = 2.0;                       // shelf-camera frames (for S) every this many simulated seconds
  bool record_frames = false;                        // keep KeyFrames (demo)
  std::function<void(const Progress&)> on_progress;  // called on state/target changes
  // Called with every effector frame the loop acts on (after the controller stepped on it);
  // the image is filled only when record_frames is set. For debugging and live views.
  std::function<void(const KeyFrame&)> on_frame;
  // Tests of the task switch: when the FSM first enters this state ("LIFT"), the episode's task
  // is given to the loop again as a new task (what an operator re-tasking, or a host resending
  // after a reconnect, does). "" = never (every experiment: their figures do not re-task).
  std::string retask_in_state;
};

struct EpisodeResult {
  // identity
  std::uint64_t seed = 0;
  std::string level;
  std::string target;
  std::string query;
  std::string config;    // ablation name
  std::string detector;  // embedded | oracle | hybrid (and which queries went to the oracle)
  // outcome
  bool success = false;
  std::string outcome;    // success | no detection | wrong object | misaligned | grasp failed |
                          // dropped | timeout | incomplete (sort); on MuJoCo also slipped |
                          // knocked over | collided | never closed on it (reason)
  bool detected = false;  // the controller's target was the right object when it grasped
  bool aligned = false;   // the target was inside the jaws' capture region when they closed
  bool grasped = false;   // the claw captured the target
  bool lifted = false;    // and still held it after LIFT
  std::string final_state;
  // timing, simulated seconds
  double total_s = 0.0;
  double first_detection_s = -1.0;
  double aligned_s = -1.0;       // ALIGN -> APPROACH ("time to center")
  double network_mean_s = 0.0;   // mean round trip (transmit frame, receive annotations)
  double inference_p95_s = 0.0;  // emulated inference, 95th percentile
  double inference_mean_s = 0.0;
  // measured on this machine (wall clock)
  double host_ms_mean = 0.0;  // JPEG + detector + noise per frame
  double host_ms_p95 = 0.0;
  double wall_s = 0.0;
  std::uint32_t frames = 0;  // effector frames the host processed
  std::uint32_t shelf_frames = 0;
  // sorting
  GoalState goal;
  std::size_t objects_of_interest = 0;
  std::size_t placed_correctly = 0;
  std::size_t misplaced = 0;      // objects on a shelf outside their group's region, or not of interest
  double similarity_final = 0.0;  // S on the final shelf view
  bool placement_check = false;   // perception::check_placement on the final shelf view
  std::uint32_t placed_by_fsm = 0;
  // determinism
  std::uint64_t trajectory_hash = 0;  // folds the world state every tick
  // demo
  std::vector<KeyFrame> key_frames;
  image::RgbImage final_shelf;
  std::vector<Detection> final_shelf_detections;
};

// The shelf-image -> gantry calibration the sort episodes place with (fit once per world config
// by calibrate_in_sim; cached by the caller).
struct PlaceCalibration {
  calib::ShelfCalibration shelf;
  double place_pitch_deg = 40.0;
};

Result<EpisodeResult> run_episode(const EpisodeSpec& spec, const PlaceCalibration* calibration = nullptr);

}  // namespace grasp::experiments
