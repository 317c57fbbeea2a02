// run_daemon's start pose and pose file (daemon_parts.hpp): where the start ramp begins, and the
// periodic and final saves of the commanded pose.
#include <spdlog/spdlog.h>

#include "daemon_parts.hpp"
#include "grasp/app/pose_store.hpp"
#include "grasp/app/safety.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::app::detail {
namespace {

using control::Joint;
using control::JointVector;

std::string describe(const JointVector& q) {
  return fmt::format(
      "yaw {:.1f} deg, pitch {:.1f} deg, roll {:.1f} deg, gantry ({:.3f}, {:.3f}, {:.3f}) m, claw {:.2f}",
      q[control::idx(Joint::kYaw)], q[control::idx(Joint::kPitch)], q[control::idx(Joint::kRoll)],
      q[control::idx(Joint::kGantryX)], q[control::idx(Joint::kGantryY)], q[control::idx(Joint::kGantryZ)],
      q[control::idx(Joint::kClaw)]);
}

JointVector sim_arm_pose(sim::SimWorld& world) {
  JointVector q = JointVector::Zero();
  world.with([&](sim::World& w) {
    const sim::JointState j = w.joints();
    q << j.yaw_deg, j.pitch_deg, j.roll_deg, j.gantry_x_m, j.gantry_y_m, j.gantry_z_m, j.claw;
  });
  return q;
}

void put_sim_arm_at(sim::SimWorld& world, const JointVector& q) {
  sim::JointState j;
  j.yaw_deg = q[control::idx(Joint::kYaw)];
  j.pitch_deg = q[control::idx(Joint::kPitch)];
  j.roll_deg = q[control::idx(Joint::kRoll)];
  j.gantry_x_m = q[control::idx(Joint::kGantryX)];
  j.gantry_y_m = q[control::idx(Joint::kGantryY)];
  j.gantry_z_m = q[control::idx(Joint::kGantryZ)];
  j.claw = q[control::idx(Joint::kClaw)];
  world.with([&](sim::World& w) { w.reset_arm(j); });
}

}  // namespace

StartPlan plan_start(const DaemonConfig& config, DaemonBackends& b, const control::ArmModel& arm) {
  StartPlan plan;
  plan.ramp.enabled = true;
  const bool sim_servo = config.fw.servo.backend == ServoBackend::kSim && b.world;
  if (sim_servo && config.run.state_dir.empty()) {
    plan.ramp.from = arm.clamp_to_limits(sim_arm_pose(*b.world), arm.home_pose());
    spdlog::info(
        "start: from the simulated arm's pose ({}); ramping to home under the slew limits (no pose file "
        "with --backend sim unless run.state_dir is set)",
        describe(plan.ramp.from));
    return plan;
  }
  plan.pose_file = resolve_state_dir(config.run.state_dir) / std::string(kPoseFileName);
  auto saved = load_pose(plan.pose_file, arm);
  if (saved) {
    plan.ramp.from = *saved;
    if (sim_servo) put_sim_arm_at(*b.world, *saved);  // the simulated arm was left there too
    spdlog::info("start: saved pose from {} ({}); ramping to home under the slew limits", plan.pose_file.string(),
                 describe(*saved));
    return plan;
  }
  plan.ramp.from = neutral_pose(arm);
  plan.ramp.rate_fraction = config.run.start_unknown_slew_fraction;
  if (saved.error().code != ErrorCode::kNotFound) spdlog::warn("pose file: {}", saved.error().message);
  spdlog::warn("start pose unknown ({}): ramping from neutral ({}) to home at {:.0f}% of the slew limits",
               saved.error().code == ErrorCode::kNotFound ? "no saved pose at " + plan.pose_file.string()
                                                          : "the saved pose is unusable",
               describe(plan.ramp.from), config.run.start_unknown_slew_fraction * 100.0);
  return plan;
}

void PoseSaver::maybe_save(const JointVector& q, std::int64_t now_us) {
  if (file_.empty() || now_us - last_us_ < interval_us_) return;
  last_us_ = now_us;
  if (has_saved_ && q == saved_) return;  // unchanged: spare the SD card
  save_now(q);
}

void PoseSaver::save_now(const JointVector& q, bool log) {
  if (file_.empty()) return;
  if (auto s = save_pose(file_, q); !s) {
    if (!warned_) spdlog::warn("pose file: {} (the next start will not know the arm's pose)", s.error().message);
    warned_ = true;
    return;
  }
  has_saved_ = true;
  saved_ = q;
  if (log) spdlog::info("pose saved to {}", file_.string());
}

}  // namespace grasp::app::detail
