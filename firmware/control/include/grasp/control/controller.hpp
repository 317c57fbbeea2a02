#pragma once
// The paper's proportional RPY controller (Method C), one update per detection frame:
//   e   = b - (0.5, 0.5)                      normalized image error
//   ẽ   = 0 if |e| < δ else e                 per-axis deadband
//   ē_t = α·ē_{t-1} + (1-α)·ẽ_t              EMA, α in [0, 0.99]
//   Δyaw   = s_yaw   · g · k_yaw   · ē_x      (degrees)
//   Δpitch = s_pitch · g · k_pitch · ē_y      (degrees)
//   Δroll  = 0                                 roll held
// Joint and slew limits are applied downstream by ArmModel, so whatever comes out of
// here can never reach the servos unbounded.

#include "grasp/control/types.hpp"

namespace grasp::control {

struct ControllerConfig {
  double deadband = 0.02;     // δ, normalized image units, [0, 0.5]
  double alpha = 0.5;         // EMA smoothing factor, [0, 0.99]
  double gain = 1.0;          // g, global gain, [0, 100]
  double k_yaw_deg = 20.0;    // degrees per unit normalized x error, [0, 360]
  double k_pitch_deg = 20.0;  // degrees per unit normalized y error, [0, 360]
  int s_yaw = 1;              // axis inversion, -1 or +1
  int s_pitch = 1;            // axis inversion, -1 or +1
};

struct RpyIncrement {
  double d_yaw_deg = 0.0;
  double d_pitch_deg = 0.0;
  double d_roll_deg = 0.0;                  // always 0: roll is held
  double ex = 0.0, ey = 0.0;                // raw error e
  double ex_db = 0.0, ey_db = 0.0;          // deadbanded error ẽ
  double ex_smooth = 0.0, ey_smooth = 0.0;  // smoothed error ē
  [[nodiscard]] bool inside_deadband() const noexcept { return ex_db == 0.0 && ey_db == 0.0; }
};

class RpyController {
 public:
  explicit RpyController(const ControllerConfig& cfg) noexcept : cfg_(cfg) {}

  // RT-safe. One controller step for the target box centre (normalized [0,1]).
  // A non-finite centre is treated as "no detection": no step, state unchanged,
  // returns a zero increment.
  RpyIncrement update(double bx, double by) noexcept;

  // RT-safe. The open-loop ablation's single adjustment: deadband, no EMA
  // (ē = ẽ), state untouched.
  [[nodiscard]] RpyIncrement one_shot(double bx, double by) const noexcept;

  // RT-safe. Forget the smoothed error (a new target is being acquired).
  void reset() noexcept {
    ex_bar_ = 0.0;
    ey_bar_ = 0.0;
  }

  [[nodiscard]] double smoothed_ex() const noexcept { return ex_bar_; }
  [[nodiscard]] double smoothed_ey() const noexcept { return ey_bar_; }
  [[nodiscard]] const ControllerConfig& config() const noexcept { return cfg_; }

 private:
  ControllerConfig cfg_;
  double ex_bar_ = 0.0;
  double ey_bar_ = 0.0;
};

// Proximity predicate (paper): A(B) = w·h / (W·H). Boxes are normalized, so W·H = 1.
// Non-finite or negative sizes give 0 (never "close").
[[nodiscard]] double area_fraction(const Box& b) noexcept;
[[nodiscard]] inline bool is_close(const Box& b, double tau_close) noexcept { return area_fraction(b) >= tau_close; }

// An observation is usable only if its box and logit are finite and its box lies in
// the normalized image (centre in [0,1], size in [0,1]). Anything else counts as
// "no detection" so garbage from the link cannot steer the arm.
[[nodiscard]] bool is_valid_observation(const Observation& o) noexcept;

}  // namespace grasp::control
