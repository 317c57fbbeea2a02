// Property: whatever arrives from the link (random, NaN, infinite or huge boxes and
// logits, random ages, clock jumps, link flaps, faults, random tasks and configs), the
// commanded joints stay inside the joint limits, never move more than the slew limit in
// one tick, and the pulses stay inside each actuator's range. 10^6 ticks in total.
#include <array>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "grasp/control/config.hpp"
#include "grasp/control/task_controller.hpp"

namespace grasp::control {
namespace {

constexpr int kStreams = 1000;
constexpr int kTicksPerStream = 1000;

double uniform(SplitMix64& r, double lo, double hi) { return lo + (hi - lo) * r.uniform(); }

// A value for a box coordinate or logit: mostly plausible, sometimes hostile.
double wild(SplitMix64& r, double garbage_p) {
  if (r.uniform() >= garbage_p) return r.uniform();
  switch (r.below(7)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return std::numeric_limits<double>::infinity();
    case 2:
      return -std::numeric_limits<double>::infinity();
    case 3:
      return 1e300;
    case 4:
      return -1e300;
    case 5:
      return uniform(r, -0.5, 1.5);
    default:
      return std::numeric_limits<double>::denorm_min();
  }
}

ControlConfig random_config(SplitMix64& r) {
  ControlConfig c;
  c.controller.deadband = uniform(r, 0.0, 0.5);
  c.controller.alpha = uniform(r, 0.0, 0.99);
  c.controller.gain = uniform(r, 0.0, 100.0);
  c.controller.k_yaw_deg = uniform(r, 0.0, 360.0);
  c.controller.k_pitch_deg = uniform(r, 0.0, 360.0);
  c.controller.s_yaw = r.below(2) ? 1 : -1;
  c.controller.s_pitch = r.below(2) ? 1 : -1;
  c.selection.strategy = static_cast<SelectionStrategy>(r.below(3));
  c.selection.seed = r.next();
  c.selection.lock_enabled = r.below(2) != 0;
  c.selection.lock_frames = 1 + static_cast<int>(r.below(5));
  c.fsm.stale_after_us = 1'000 + r.below(500'000);
  c.fsm.hold_timeout_us = r.below(1'000'000);
  c.fsm.terminate_missed_frames = 1 + static_cast<int>(r.below(50));
  c.fsm.lost_frames = 1 + static_cast<int>(r.below(10));
  c.fsm.align_frames = 1 + static_cast<int>(r.below(4));
  c.fsm.open_loop = r.below(4) == 0;
  c.fsm.tau_close = uniform(r, 0.0001, 0.5);
  c.fsm.grasp_us = r.below(300'000);
  c.fsm.release_us = r.below(300'000);
  c.fsm.settle_us = r.below(100'000);
  c.fsm.safe_pose_keeps_claw = r.below(2) != 0;
  c.fsm.approach_step_per_frame = uniform(r, -0.2, 0.2);
  for (auto& j : c.arm.joints) j.slew_per_tick = j.slew_per_tick * uniform(r, 0.01, 20.0);
  return c;
}

Task random_task(SplitMix64& r) {
  Task t;
  t.group_count = 1 + r.below(4);
  for (std::uint32_t g = 0; g < t.group_count; ++g) {
    t.groups[g].place_target = GantryTarget{uniform(r, -1.0, 2.0), uniform(r, -1.0, 2.0), uniform(r, -1.0, 2.0)};
    t.groups[g].max_objects = static_cast<std::uint16_t>(r.below(3));
  }
  return t;
}

TEST(ControlProperty, MillionRandomTicksStayWithinJointSlewAndPulseLimits) {
  SplitMix64 r(0x6A09E667F3BCC908ULL);
  std::array<int, kNumTaskStates> visits{};
  long checked = 0;
  for (int s = 0; s < kStreams; ++s) {
    const ControlConfig cfg = random_config(r);
    TaskController ctl(cfg);
    const ArmModel& arm = ctl.arm();
    const double garbage_p = s % 2 == 0 ? 0.0 : uniform(r, 0.0, 0.5);  // half the streams are plausible
    const double big_p = uniform(r, 0.0, 0.3);

    TickInput in;
    std::int64_t now = static_cast<std::int64_t>(r.below(1u << 30));
    in.has_feedback = r.below(2) != 0;
    for (int j = 0; j < static_cast<int>(kNumJoints); ++j) in.feedback[j] = wild(r, 0.5) * 200.0 - 100.0;
    JointVector prev = JointVector::Zero();

    for (int t = 0; t < kTicksPerStream; ++t) {
      now += static_cast<std::int64_t>(r.below(40'000));
      if (r.below(200) == 0) now -= static_cast<std::int64_t>(r.below(100'000));  // clock jump back
      in.now_us = now;

      if (r.below(3) != 0) {  // a new detection frame
        const std::uint32_t age_kind = r.below(10);
        const std::int64_t age = age_kind < 7   ? static_cast<std::int64_t>(r.below(60'000))
                                 : age_kind < 9 ? static_cast<std::int64_t>(r.below(2'000'000))
                                                : -static_cast<std::int64_t>(r.below(10'000));
        in.detections.clear();
        in.detections.capture_us = now - age;
        const std::uint32_t n = r.below(6);
        for (std::uint32_t i = 0; i < n; ++i) {
          Observation o;
          o.group = static_cast<std::uint8_t>(r.below(5));
          o.box = Box{wild(r, garbage_p), wild(r, garbage_p), wild(r, garbage_p), wild(r, garbage_p)};
          if (r.uniform() < big_p)
            o.box.w = o.box.h = uniform(r, 0.4, 1.0);
          else if (garbage_p == 0.0)
            o.box.w = o.box.h = uniform(r, 0.0, 0.3);
          o.logit = wild(r, garbage_p);
          in.detections.push(o);
        }
      }
      in.link_up = r.below(20) != 0;
      in.has_similarity = r.below(10) == 0;
      in.similarity = wild(r, garbage_p);
      in.similarity_us = now - static_cast<std::int64_t>(r.below(1'000'000));
      in.gripper = static_cast<GripperState>(r.below(4));
      in.fault = r.below(3000) == 0 ? static_cast<FaultCode>(1 + r.below(5)) : FaultCode::kNone;
      if (ctl.state() == TaskState::kFault && r.below(30) == 0) (void)ctl.clear_fault();
      if ((ctl.state() == TaskState::kIdle || ctl.state() == TaskState::kDone) && r.below(10) == 0)
        (void)ctl.start(random_task(r), now);
      if (r.below(5000) == 0) ctl.stop();

      const TickOutput out = ctl.step(in);
      ++visits[static_cast<std::size_t>(out.state)];
      for (std::size_t j = 0; j < kNumJoints; ++j) {
        const int k = static_cast<int>(j);
        const JointLimits& l = arm.limits(static_cast<Joint>(j));
        const double q = out.joints[k];
        ASSERT_TRUE(std::isfinite(q) && q >= l.min && q <= l.max)
            << "stream " << s << " tick " << t << " joint " << joint_name(static_cast<Joint>(j)) << " = " << q;
        if (t > 0) {
          // No slack: the limiter guarantees the step in floating point too.
          ASSERT_LE(std::fabs(q - prev[k]), l.slew_per_tick)
              << "stream " << s << " tick " << t << " joint " << joint_name(static_cast<Joint>(j));
        }
      }
      for (std::uint32_t i = 0; i < out.actuator_count; ++i) {
        const ActuatorConfig& a = arm.config().actuators[i];
        ASSERT_TRUE(std::isfinite(out.pulses_us[i]) && out.pulses_us[i] >= a.pulse_min_us &&
                    out.pulses_us[i] <= a.pulse_max_us)
            << "stream " << s << " tick " << t << " actuator " << a.name << " = " << out.pulses_us[i];
      }
      prev = out.joints;
      ++checked;
    }
  }
  EXPECT_EQ(checked, static_cast<long>(kStreams) * kTicksPerStream);
  // The streams must actually exercise the machine, not idle in one state.
  for (std::size_t st = 0; st < kNumTaskStates; ++st)
    EXPECT_GT(visits[st], 0) << "state never visited: " << to_string(static_cast<TaskState>(st));
}

}  // namespace
}  // namespace grasp::control
