#pragma once
// Value types shared by the control components: joints, observations, detection frames.
// Everything here is fixed-capacity so the per-tick path never allocates.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include <Eigen/Core>

#include "grasp/proto/scene.hpp"

namespace grasp::control {

// The arm's joint space. Units: yaw/pitch/roll in degrees, gantry axes in metres,
// claw normalized [0,1] (0 = fully open, 1 = fully closed).
enum class Joint : std::uint8_t { kYaw = 0, kPitch, kRoll, kGantryX, kGantryY, kGantryZ, kClaw };
inline constexpr std::size_t kNumJoints = 7;

// Config/JSON names, with units: "yaw_deg", "pitch_deg", "roll_deg", "gantry_x_m",
// "gantry_y_m", "gantry_z_m", "claw".
std::string_view joint_name(Joint j) noexcept;
bool parse_joint_name(std::string_view name, Joint& out) noexcept;

using JointVector = Eigen::Matrix<double, static_cast<int>(kNumJoints), 1>;

constexpr int idx(Joint j) noexcept { return static_cast<int>(j); }

// One effector-camera detection, reduced to what control needs. `group` is the index of
// the task group whose query produced it (the detector's label is always one of the
// group queries, so group index == label identity). Box normalized [0,1], centre format.
struct Observation {
  std::uint8_t group = 0;
  Box box;
  double logit = 0.0;
};

inline constexpr std::size_t kMaxObservations = 32;

// The latest detections for one effector-camera frame. `capture_us` is the Pi-side
// capture time of the frame they were computed on (same clock as TickInput::now_us);
// the detection age is now_us - capture_us. capture_us < 0 means "no frame yet".
struct DetectionFrame {
  std::int64_t capture_us = -1;
  std::uint32_t count = 0;
  std::array<Observation, kMaxObservations> items{};

  // RT-safe. Returns false (and drops the observation) when full.
  bool push(const Observation& o) noexcept {
    if (count >= kMaxObservations) return false;
    items[count++] = o;
    return true;
  }
  void clear() noexcept { count = 0; }
  [[nodiscard]] bool has_frame() const noexcept { return capture_us >= 0; }
};

// Gantry position in metres (the app computes it for a group's region from the
// shelf-image -> gantry homography).
struct GantryTarget {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
};

}  // namespace grasp::control
