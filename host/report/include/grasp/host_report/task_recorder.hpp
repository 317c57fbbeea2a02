#pragma once
// A task report from what grasp-host sees: the robot's FSM states and progress (Telemetry),
// its effector frames with the detections it was sent, and its shelf frames with the goal
// similarity S. `grasp-host serve --report DIR` writes it when the task ends (DONE) or at
// shutdown; `./grasp demo` shows it. Works the same on the real arm: nothing here knows about
// the simulator.
//
// Threads: a TaskRecorder is a host_link::ServerObserver: on_frame runs on the robot's worker
// thread, on_telemetry on the network thread, the rest on any thread; all under one mutex.
// It copies a JPEG only when it keeps the frame (a key moment, or the newest shelf view), so the
// per-frame cost is a few counters. Memory is bounded: at most kMaxKeyFrames effector frames,
// one shelf frame, and bounded timing/timeline samples.
//
// Report folder: goal.png (the goal state), contact_sheet.png (annotated frames at key moments
// and the final shelf view), final_shelf.png (the last shelf frame with the goal regions and its
// detections), metrics.json (outcome as the host knows it: final state, objects placed per the
// firmware, S, the per-object placement check, frames, stage timings, the state timeline).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grasp/host_link/server.hpp"
#include "grasp/perception/similarity.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::host_report {

inline constexpr std::size_t kMaxKeyFrames = 19;  // a 4 x 5 sheet with the final shelf view
inline constexpr std::size_t kMaxTimingSamples = 100'000;
inline constexpr std::size_t kMaxTimeline = 2'000;

class TaskRecorder final : public host_link::ServerObserver {
 public:
  // Records task `task_id` (its goal plans the picture and the checks); now_us is the wall clock
  // (injected for tests).
  TaskRecorder(std::uint32_t task_id, GoalState goal, std::function<std::int64_t()> now_us,
               perception::SimilarityConfig similarity = {});

  void on_frame(const host_link::FrameRecord& record) noexcept override;
  void on_telemetry(const std::string& robot, const proto::TelemetryMsg& telemetry) noexcept override;

  // The robot reported DONE after having worked on the task.
  [[nodiscard]] bool done() const;
  // A one-line progress summary: "robot grasp-sim: APPROACH, target 'blue objects', S 0.42, placed 2".
  [[nodiscard]] std::string progress() const;
  [[nodiscard]] nlohmann::json metrics() const;
  // Writes the report folder (created if needed). Errors name the file.
  Status write(const std::filesystem::path& dir) const;

 private:
  struct KeptFrame {
    std::string label;  // why it was kept
    double t_s = 0.0;   // the robot's task time: capture time since the task's first frame
    std::string state;
    std::vector<std::uint8_t> jpeg;
    std::vector<Detection> detections;
    bool has_target = false;
    Box target{};
  };

  mutable std::mutex mu_;
  std::uint32_t task_id_;
  GoalState goal_;
  std::vector<perception::LabeledBox> goal_boxes_;
  std::function<std::int64_t()> now_us_;
  perception::SimilarityConfig similarity_;

  std::string robot_;
  std::int64_t start_us_ = -1;
  std::int64_t first_capture_us_ = -1;  // the robot's clock: capture time of the task's first frame
  std::string state_;
  bool worked_ = false;  // left IDLE at least once
  bool done_ = false;
  std::uint32_t placed_ = 0;
  bool has_target_ = false;
  std::uint8_t target_group_ = 0;
  Box target_box_{};
  std::string kept_state_;  // the state of the last kept effector frame
  bool first_detection_kept_ = false;
  std::vector<KeptFrame> key_frames_;
  KeptFrame last_shelf_;
  double last_similarity_ = -1.0;
  double max_similarity_ = -1.0;
  std::uint64_t effector_frames_ = 0;
  std::uint64_t shelf_frames_ = 0;
  std::vector<double> decode_ms_, inference_ms_;
  nlohmann::json timeline_ = nlohmann::json::array();
};

}  // namespace grasp::host_report
