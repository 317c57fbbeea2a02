#include "grasp/control/types.hpp"

#include <array>

namespace grasp::control {
namespace {
constexpr std::array<std::string_view, kNumJoints> kJointNames = {"yaw_deg",    "pitch_deg",  "roll_deg", "gantry_x_m",
                                                                  "gantry_y_m", "gantry_z_m", "claw"};
}  // namespace

std::string_view joint_name(Joint j) noexcept {
  const auto i = static_cast<std::size_t>(j);
  return i < kNumJoints ? kJointNames[i] : std::string_view{"?"};
}

bool parse_joint_name(std::string_view name, Joint& out) noexcept {
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (kJointNames[i] == name) {
      out = static_cast<Joint>(i);
      return true;
    }
  }
  return false;
}

}  // namespace grasp::control
