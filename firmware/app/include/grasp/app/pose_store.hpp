#pragma once
// The last commanded pose, kept across restarts: no servo backend reads its position back, so
// after a crash or a reboot this file is the best knowledge of where the arm is.
//
// File: <state dir>/pose.json, {"format": "grasp-fw pose", "version": 1, "joints": {"yaw_deg": 0.0,
// ..., "claw": 0.0}}. Written atomically (write_file_atomic): a crash mid-write leaves the old file
// or the new one, never a torn one. The daemon writes it every run.pose_save_interval_ms while the
// pose changes, and once more after the shutdown move. Not RT: call from a non-RT thread.
//
// State dir: run.state_dir when set, else $STATE_DIRECTORY (systemd's StateDirectory=grasp; the
// first entry if it lists several), else /var/lib/grasp.

#include <filesystem>
#include <string>
#include <string_view>

#include "grasp/control/arm.hpp"
#include "grasp/control/types.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::app {

inline constexpr std::string_view kDefaultStateDir = "/var/lib/grasp";
inline constexpr std::string_view kPoseFileName = "pose.json";

// configured (run.state_dir) if not empty, else $STATE_DIRECTORY's first entry, else the default.
[[nodiscard]] std::filesystem::path resolve_state_dir(const std::string& configured);

// Writes `content` to a temporary file beside `path` (path + ".tmp"), fsyncs it, renames it over
// `path` and fsyncs the directory. On any failure `path` is left as it was; the error names the
// file and the step.
Status write_file_atomic(const std::filesystem::path& path, std::string_view content);

// The pose file's text for `q`.
[[nodiscard]] std::string pose_to_json(const control::JointVector& q);

// Saves `q` (write_file_atomic).
Status save_pose(const std::filesystem::path& path, const control::JointVector& q);

// Reads a saved pose. ErrorCode::kNotFound: no file (a first start). Anything else means the file
// is there but unusable (unreadable, not JSON, wrong format or version, a joint missing, not
// finite or outside its limits in `arm`), and the message says which, naming the file.
Result<control::JointVector> load_pose(const std::filesystem::path& path, const control::ArmModel& arm);

}  // namespace grasp::app
