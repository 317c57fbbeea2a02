#pragma once
// Constants shared by the task FSM's source files (task_controller.cpp, task_states_*.cpp).
// Private to the library: not installed, not included from outside src/.

namespace grasp::control::task_detail {

inline constexpr double kClawOpen = 0.0;
inline constexpr double kClawClosed = 1.0;
// A joint counts as at its target within this (the limiter is exact, so this only absorbs rounding).
inline constexpr double kReachTolerance = 1e-9;
inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace grasp::control::task_detail
