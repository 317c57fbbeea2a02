#pragma once
// libgpiod (v1.6 API) GPIO lines for SoftPwmServo. Separate CMake target grasp_hal_gpiod
// (pkg-config libgpiod); this header does not include <gpiod.h>.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "grasp/hal/clock.hpp"
#include "grasp/hal/soft_pwm.hpp"

namespace grasp::hal {

struct GpiodServoOptions {
  std::string chip = "gpiochip0";      // name under /dev, or a full path
  std::vector<unsigned> line_offsets;  // BCM GPIO numbers on a Pi 4
  SoftPwmOptions pwm;
};

// Requests each line as an output (consumer "grasp-fw", initially low). An absent chip gives
// "servo: /dev/gpiochipN not found ...".
Result<std::vector<std::unique_ptr<GpioLine>>> open_gpiod_lines(const std::string& chip,
                                                                const std::vector<unsigned>& offsets);
Result<std::unique_ptr<ServoOutput>> create_gpiod_servo(Clock& clock, const GpiodServoOptions& options);

}  // namespace grasp::hal
