#pragma once
// The firmware configuration that matches the simulated arm, so the REAL control code drives
// the sim exactly as it would drive the hardware: the actuator table (mixing rows, neutral
// pulse, µs per unit, pulse range) is read off the sim's channel specs, joint limits off the
// sim's mechanical ranges, and the FSM's search/approach geometry off the sim's arm and table.
// Nothing here is fitted to a result; DESIGN and the sim README say why each value is what it is.

#include <cstdint>
#include <vector>

#include "grasp/control/config.hpp"
#include "grasp/experiments/latency.hpp"
#include "grasp/sim/world.hpp"

namespace grasp::experiments {

inline constexpr std::int64_t kLoopPeriodUs = 20'000;  // 50 Hz, the servo frame rate

// The world the experiments run in: the sim defaults with a neutral grey table top. The
// embedded colour detector segments by hue; on the default wood-look table every brown object
// (two of the paper's nine) merges with the table and is never found, which would measure the
// table, not the system. GroundingDINO has no such problem, so the grey table is the fairer
// stand-in for the paper's setup.
sim::WorldConfig experiment_world_config();

// The arm pose experiments start from: the FSM's search pose (above the near half of the table,
// looking down), which is also the control config's home pose.
sim::JointState search_start_pose();

// Sorting: gantry search positions that together cover the table (the claw reaches ~16 cm from
// the pivot, so one position covers about a third of it). The first is search_start_pose().
std::vector<control::GantryTarget> sort_search_stations();

// The control config for `world`'s arm at 50 Hz. Detection timing (stale_after, the search
// sweep period, lost-frame counts) is scaled to `latency`, because a loop whose detections
// arrive 3.5 s late needs a stale limit above 3.5 s or it never leaves HOLD.
control::ControlConfig control_config_for_sim(const sim::WorldConfig& world, const LatencyConfig& latency);

}  // namespace grasp::experiments
