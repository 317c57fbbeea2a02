#pragma once
// One simulated actuator: pulse width in, shaft position out.
//
// The chain, in the order a real hobby servo on a PCA9685 applies it:
//   pulse_us --quantize(pulse_step_us)--> clamp to [pulse_min_us, pulse_max_us]
//            --> target = (pulse - neutral_us) / us_per_unit   (deg for servos, m for gantry
//                axes, [0,1] for the claw), clamped to the mechanical range [value_min, value_max].
//   The map is the inverse of control::ArmModel's pulse = neutral_us + us_per_unit * a, so a sim
//   ActuatorSpec can be filled from the firmware's ActuatorConfig.
//   motor:   moves only while |target - motor| > deadzone (the servo's internal dead band),
//            with velocity = clamp((target - motor) / tau, -max_speed, +max_speed)
//            (first-order lag with a speed limit; tau = 0 means purely rate-limited),
//            never overshooting the target;
//   output:  the shaft follows the motor through a gear play of `backlash` (a classic
//            backlash/play operator: it moves only once the motor has taken up the gap).
// Pure logic, no I/O, no allocation; safe to call from any thread that owns it.

#include <cstdint>
#include <string>

#include "grasp/proto/result.hpp"

namespace grasp::sim {

struct ActuatorSpec {
  std::string name;  // "yaw", "wrist_m1", "gantry_x", ...
  double pulse_min_us = 500.0;
  double pulse_max_us = 2500.0;
  double neutral_us = 1500.0;          // pulse at value 0
  double us_per_unit = 1000.0 / 90.0;  // µs per deg / m / claw unit; negative = reversed horn
  double value_min = -90.0;            // mechanical range of the output, value units
  double value_max = 90.0;
  double pulse_step_us = 20000.0 / 4096.0;  // PCA9685 at 50 Hz: 4.8828 us; 0 = no quantization
  double max_speed = 300.0;                 // value units per second (deg/s, m/s); must be > 0
  double tau_s = 0.03;                      // first-order lag time constant; 0 = rate-limited only
  double deadzone = 0.3;                    // value units; motor holds while |target - motor| <= deadzone
  double backlash = 0.5;                    // value units of gear play between motor and output shaft
  double initial_value = 0.0;

  [[nodiscard]] Status validate() const;
  // A typical MG996R-class hobby servo (the paper's claw arm): 500-2500 us = -90..+90 deg,
  // ~300 deg/s unloaded, ~0.3 deg dead band, ~0.5 deg gear play.
  static ActuatorSpec hobby_servo(std::string name);
  // A belt/lead-screw gantry axis: rate-limited only, 500-2500 us mapped to [lo_m, hi_m].
  static ActuatorSpec gantry_axis(std::string name, double lo_m, double hi_m, double speed_m_per_s);
  // The claw servo: 1000-2000 us = 0 (open) .. 1 (closed), ~2 units/s.
  static ActuatorSpec claw_servo(std::string name);
};

class ServoModel {
 public:
  explicit ServoModel(const ActuatorSpec& spec);

  // Latest commanded pulse; takes effect from the next step().
  void command_pulse_us(double pulse_us) noexcept;
  // Direct target in value units (used when no pulse chain is wanted, e.g. tests or
  // teleporting a scenario start). Clamped to the value range.
  void command_value(double value) noexcept;
  // Place motor and shaft at `value` with no motion (scenario start).
  void reset(double value) noexcept;

  void step(double dt_s) noexcept;

  [[nodiscard]] double target() const noexcept { return target_; }
  [[nodiscard]] double motor() const noexcept { return motor_; }
  [[nodiscard]] double output() const noexcept { return output_; }
  [[nodiscard]] double quantized_pulse_us() const noexcept { return pulse_q_us_; }
  [[nodiscard]] const ActuatorSpec& spec() const noexcept { return spec_; }
  [[nodiscard]] double pulse_to_value(double pulse_us) const noexcept;
  [[nodiscard]] double value_to_pulse(double value) const noexcept;

 private:
  ActuatorSpec spec_;
  double pulse_q_us_ = 1500.0;
  double target_ = 0.0;
  double motor_ = 0.0;
  double output_ = 0.0;
};

}  // namespace grasp::sim
