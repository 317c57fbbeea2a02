#pragma once
// The task FSM test rig shared by the fsm_*_test.cpp files: a test config, observation helpers,
// and Rig, which drives a TaskController tick by tick with an injected clock.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <ostream>
#include <vector>

#include <gtest/gtest.h>

#include "grasp/control/config.hpp"
#include "grasp/control/table_point.hpp"
#include "grasp/control/task_controller.hpp"

namespace grasp::control {

// Readable failures: "SEARCH" instead of "1-byte object <01>".
inline void PrintTo(TaskState s, std::ostream* os) { *os << to_string(s); }

namespace fsm_test {

inline constexpr std::int64_t kTickUs = 10'000;    // 100 Hz test loop
inline constexpr std::int64_t kLatencyUs = 5'000;  // capture -> detections

inline ControlConfig test_config() {
  ControlConfig c;
  c.controller = ControllerConfig{0.05, 0.0, 1.0, 10.0, 10.0, 1, 1};
  // The FSM is tested on its own here; the lock (and its dropout rule) in selection_test.
  c.selection.lock_enabled = false;
  c.fsm.stale_after_us = 100'000;
  c.fsm.hold_timeout_us = 500'000;
  c.fsm.terminate_missed_frames = 5;
  c.fsm.lost_frames = 2;
  c.fsm.align_frames = 2;
  c.fsm.align_tolerance = 0.05;  // = the deadband
  c.fsm.tau_close = 0.2;
  c.fsm.tau_similarity = 0.8;
  c.fsm.grasp_us = 300'000;  // longer than the claw's 20 ticks to close
  c.fsm.release_us = 100'000;
  c.fsm.settle_us = 40'000;
  c.fsm.search_period_us = 1'000'000;
  return c;
}

inline Observation small(std::uint8_t group = 0, double cx = 0.5, double cy = 0.5, double logit = 0.9) {
  return Observation{group, Box{cx, cy, 0.1, 0.1}, logit};
}
inline Observation big(std::uint8_t group = 0) { return Observation{group, Box{0.5, 0.5, 0.5, 0.5}, 0.9}; }

inline Task make_task(std::uint32_t groups, std::uint16_t max_objects = 1) {
  Task t;
  t.group_count = groups;
  for (std::uint32_t g = 0; g < groups; ++g) {
    t.groups[g].place_target = GantryTarget{0.32 + 0.02 * g, 0.2, 0.2};
    t.groups[g].max_objects = max_objects;
  }
  return t;
}

class Rig {
 public:
  explicit Rig(const ControlConfig& cfg = test_config()) : cfg(cfg), ctl(cfg) { in.link_up = true; }

  // One tick with a fresh frame holding `obs`.
  TickOutput tick(std::initializer_list<Observation> obs = {}) { return tick(std::vector<Observation>(obs)); }
  TickOutput tick(const std::vector<Observation>& obs) {
    now += kTickUs;
    in.now_us = now;
    in.detections.clear();
    in.detections.capture_us = now - kLatencyUs;
    for (const auto& o : obs) in.detections.push(o);
    return last = ctl.step(in);
  }
  // One tick with the previous frame (no new detections).
  TickOutput tick_same() {
    now += kTickUs;
    in.now_us = now;
    return last = ctl.step(in);
  }
  TickOutput tick_at(std::int64_t t_us) {
    now = t_us;
    in.now_us = now;
    return last = ctl.step(in);
  }
  // Tick with fresh empty frames until `s` (true) or `max` ticks (false).
  bool run_until(TaskState s, int max = 2000, const std::function<TickOutput(Rig&)>& f = nullptr) {
    for (int i = 0; i < max; ++i) {
      const TickOutput o = f ? f(*this) : tick();
      if (o.state == s) return true;
    }
    return false;
  }
  void start(const Task& t = make_task(1)) { ASSERT_TRUE(ctl.start(t, now)); }
  // SEARCH trusts only frames captured after the gantry settled at the station: tick empty
  // frames until it has.
  void settle_search() {
    for (int i = 0; i < 5000; ++i) {
      if (tick().has(kFlagStationReady)) return;
    }
    FAIL() << "the gantry never settled at the search station";
  }

  // Walks the nominal path up to `s`.
  void drive_to(TaskState s, const Task& t = make_task(1)) {
    tick();
    if (s == TaskState::kIdle) return;
    start(t);
    settle_search();
    if (s == TaskState::kSearch) {
      tick();
      return;
    }
    tick({small()});  // SEARCH -> ALIGN, first in-deadband frame
    if (s == TaskState::kAlign) return;
    tick({small()});  // second in-deadband frame -> APPROACH
    if (s == TaskState::kApproach) return;
    tick({big()});
    if (s == TaskState::kGrasp) return;
    ASSERT_TRUE(run_until(s));
  }

  ControlConfig cfg;
  TaskController ctl;
  TickInput in;
  TickOutput last;
  std::int64_t now = 1'000'000;
};

}  // namespace fsm_test
}  // namespace grasp::control
