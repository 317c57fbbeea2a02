#pragma once
// Where SEARCH looks, and for how long: the search stations (gantry positions), the yaw sweep at
// a station, and the run of stations that came up empty. The task FSM (task_controller.hpp) owns
// one and tells it what happened; it decides nothing about the arm itself.
//
//   SearchPattern sp(cfg.fsm);
//   sp.reset();                           // new task: station 0, nothing settled, nothing empty
//   gantry -> sp.station_target(); once it is there and settled: sp.settled_at(now_us);
//   each tick in SEARCH: yaw = sp.sweep_yaw_at(now_us);
//   nothing of interest for N frames:     if (sp.mark_empty()) -> DONE (every station was empty)
//   an object centred on: sp.not_empty(); one delivered: sp.delivered(now_us)
//
// Time is an input; pure and RT-safe (no allocation).

#include <cstdint>

#include "grasp/control/fsm_config.hpp"
#include "grasp/control/types.hpp"

namespace grasp::control {

class SearchPattern {
 public:
  explicit SearchPattern(const FsmConfig& f) noexcept;

  // New task: the first station, not settled there, no station empty yet.
  void reset() noexcept;

  // search_station_count, capped at kMaxSearchStations; 1 (the search position) when it is 0.
  [[nodiscard]] std::uint32_t station_count() const noexcept;
  [[nodiscard]] std::uint32_t station() const noexcept { return station_; }
  // The gantry position of the current station.
  [[nodiscard]] const GantryTarget& station_target() const noexcept;
  [[nodiscard]] double pitch_deg() const noexcept { return pitch_deg_; }

  // The gantry has settled at the station (at the search pitch): from now on frames show it, and
  // the sweep starts from mid-range. The station's clock (station_timeout) starts at the first
  // settling there.
  void settled_at(std::int64_t now_us) noexcept;
  // The gantry moved off the station: it must settle again before frames count.
  void left() noexcept { ready_us_ = -1; }
  [[nodiscard]] bool ready() const noexcept { return ready_us_ >= 0; }
  // A frame captured at capture_us shows the station: captured after the gantry settled there.
  [[nodiscard]] bool shows_station(std::int64_t capture_us) const noexcept {
    return ready_us_ >= 0 && capture_us >= ready_us_;
  }

  // The sweep restarts from mid-range at now_us (each entry into SEARCH).
  void restart_sweep(std::int64_t now_us) noexcept { sweep_start_us_ = now_us; }
  [[nodiscard]] std::int64_t sweep_start_us() const noexcept { return sweep_start_us_; }
  // The sweep's yaw at loop time t_us: a triangle wave over [search_yaw_min_deg,
  // search_yaw_max_deg] with period search_period_us, from mid-range at sweep_start_us(); held at
  // mid-range while the gantry has not settled (or before the sweep started).
  [[nodiscard]] double sweep_yaw_at(std::int64_t t_us) const noexcept;

  // Something at this station was centred on: the run of empty stations starts again.
  void not_empty() noexcept { empty_stations_ = 0; }
  // Something was delivered from this station: not empty, and its clock restarts.
  void delivered(std::int64_t now_us) noexcept;
  // station_timeout_us (> 0) has passed since the station's clock started.
  [[nodiscard]] bool timed_out(std::int64_t now_us) const noexcept;
  // The current station came up empty (or was abandoned). Returns true when every station in a
  // row has (the search is over; the station stays); otherwise moves on to the next station,
  // which must be reached and settled at first.
  bool mark_empty() noexcept;

 private:
  GantryTarget position_;
  std::uint32_t configured_count_ = 0;
  std::array<GantryTarget, kMaxSearchStations> stations_{};
  double yaw_min_deg_ = 0.0;
  double yaw_max_deg_ = 0.0;
  std::int64_t period_us_ = 1;
  double pitch_deg_ = 0.0;
  std::int64_t station_timeout_us_ = 0;

  std::uint32_t station_ = 0;
  std::uint32_t empty_stations_ = 0;  // stations in a row that came up empty
  std::int64_t ready_us_ = -1;        // gantry settled at station_ since (-1: not there)
  std::int64_t sweep_start_us_ = 0;   // time base of the sweep
  std::int64_t since_us_ = -1;        // the station's clock: first settled there, or last delivery (-1: not yet)
};

}  // namespace grasp::control
