#pragma once
// grasp-bench calibrate (calibrate_command.cpp), kept out of main.cpp.
#include <string>

namespace grasp::experiments {

// Exit 0, or 1 with the error on stderr.
int run_calibrate_command(const std::string& cal_out, const std::string& points_out, const std::string& method,
                          double threshold_mm, const std::string& board_png);

}  // namespace grasp::experiments
