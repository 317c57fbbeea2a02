#pragma once
// The plane_axes / fixed_axis pair that both the shelf calibration (homography.cpp) and the
// calibration inputs (shelf_inputs.cpp) read: one rule, so the two files cannot drift apart.

#include <array>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "grasp/session/json_reader.hpp"

namespace grasp::calib::detail {

inline constexpr std::array<std::string_view, 3> kGantryAxes = {"gantry_x_m", "gantry_y_m", "gantry_z_m"};

// Reads "plane_axes" (two distinct gantry axis names) and "fixed_axis" (the third) into `s`'s
// section; failures are recorded in `s` with the offending path.
inline void parse_gantry_axes(session::JsonSection& s, std::array<std::string, 2>& plane_axes,
                              std::string& fixed_axis) {
  if (const nlohmann::json* a = s.array("plane_axes", 2, 2, "gantry axis names")) {
    for (std::size_t i = 0; i < 2 && s.ok(); ++i) {
      const nlohmann::json& v = (*a)[i];
      if (!v.is_string() || !session::Names(kGantryAxes).contains(v.get_ref<const std::string&>())) {
        s.fail_at(s.path("plane_axes") + "[" + std::to_string(i) + "]",
                  "must be one of " + session::Names(kGantryAxes).joined() + ", got " + session::show_json(v));
      } else {
        plane_axes[i] = v.get<std::string>();
      }
    }
  }
  s.choice("fixed_axis", fixed_axis, kGantryAxes);
  if (s.ok() && (plane_axes[0] == plane_axes[1] || fixed_axis == plane_axes[0] || fixed_axis == plane_axes[1])) {
    s.fail("plane_axes", "must be two distinct gantry axes, neither of them fixed_axis (" + fixed_axis + "), got [\"" +
                             plane_axes[0] + "\", \"" + plane_axes[1] + "\"]");
  }
}

}  // namespace grasp::calib::detail
