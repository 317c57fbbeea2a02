#include "grasp/control/controller.hpp"

#include <cmath>

namespace grasp::control {
namespace {

// Paper: ẽ = 0 when |e| < δ, else e (strict inequality: an error of exactly δ passes).
double deadband(double e, double delta) noexcept { return std::fabs(e) < delta ? 0.0 : e; }

}  // namespace

RpyIncrement RpyController::update(double bx, double by) noexcept {
  RpyIncrement inc;
  if (!std::isfinite(bx) || !std::isfinite(by)) return inc;
  inc.ex = bx - 0.5;
  inc.ey = by - 0.5;
  inc.ex_db = deadband(inc.ex, cfg_.deadband);
  inc.ey_db = deadband(inc.ey, cfg_.deadband);
  ex_bar_ = cfg_.alpha * ex_bar_ + (1.0 - cfg_.alpha) * inc.ex_db;
  ey_bar_ = cfg_.alpha * ey_bar_ + (1.0 - cfg_.alpha) * inc.ey_db;
  inc.ex_smooth = ex_bar_;
  inc.ey_smooth = ey_bar_;
  inc.d_yaw_deg = cfg_.s_yaw * (cfg_.gain * cfg_.k_yaw_deg) * ex_bar_;
  inc.d_pitch_deg = cfg_.s_pitch * (cfg_.gain * cfg_.k_pitch_deg) * ey_bar_;
  inc.d_roll_deg = 0.0;
  return inc;
}

RpyIncrement RpyController::one_shot(double bx, double by) const noexcept {
  RpyIncrement inc;
  if (!std::isfinite(bx) || !std::isfinite(by)) return inc;
  inc.ex = bx - 0.5;
  inc.ey = by - 0.5;
  inc.ex_db = deadband(inc.ex, cfg_.deadband);
  inc.ey_db = deadband(inc.ey, cfg_.deadband);
  inc.ex_smooth = inc.ex_db;
  inc.ey_smooth = inc.ey_db;
  inc.d_yaw_deg = cfg_.s_yaw * (cfg_.gain * cfg_.k_yaw_deg) * inc.ex_db;
  inc.d_pitch_deg = cfg_.s_pitch * (cfg_.gain * cfg_.k_pitch_deg) * inc.ey_db;
  return inc;
}

double area_fraction(const Box& b) noexcept {
  if (!std::isfinite(b.w) || !std::isfinite(b.h) || b.w <= 0.0 || b.h <= 0.0) return 0.0;
  return b.w * b.h;  // W·H = 1 for normalized boxes
}

bool is_valid_observation(const Observation& o) noexcept {
  const Box& b = o.box;
  auto in01 = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  return in01(b.cx) && in01(b.cy) && in01(b.w) && in01(b.h) && std::isfinite(o.logit);
}

}  // namespace grasp::control
