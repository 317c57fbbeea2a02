#include "grasp/control/search_pattern.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::control {
namespace {

// Triangle wave in [0,1] with period 1; phase 0.25 gives 0.5 so a sweep starts mid-range.
double triangle(double phase) noexcept {
  double p = phase - std::floor(phase);
  return p < 0.5 ? 2.0 * p : 2.0 - 2.0 * p;
}

}  // namespace

SearchPattern::SearchPattern(const FsmConfig& f) noexcept
    : position_(f.search_position),
      configured_count_(f.search_station_count),
      stations_(f.search_stations),
      yaw_min_deg_(f.search_yaw_min_deg),
      yaw_max_deg_(f.search_yaw_max_deg),
      period_us_(f.search_period_us),
      pitch_deg_(f.search_pitch_deg),
      station_timeout_us_(f.station_timeout_us) {}

void SearchPattern::reset() noexcept {
  station_ = 0;
  empty_stations_ = 0;
  ready_us_ = -1;
  since_us_ = -1;
}

std::uint32_t SearchPattern::station_count() const noexcept {
  return configured_count_ == 0
             ? 1u
             : std::min<std::uint32_t>(configured_count_, static_cast<std::uint32_t>(kMaxSearchStations));
}

const GantryTarget& SearchPattern::station_target() const noexcept {
  return configured_count_ == 0 ? position_ : stations_[station_ % station_count()];
}

void SearchPattern::settled_at(std::int64_t now_us) noexcept {
  ready_us_ = now_us;
  sweep_start_us_ = now_us;
  if (since_us_ < 0) since_us_ = now_us;
}

double SearchPattern::sweep_yaw_at(std::int64_t t_us) const noexcept {
  const double dt_us = ready_us_ < 0 || t_us < sweep_start_us_ ? 0.0 : static_cast<double>(t_us - sweep_start_us_);
  const double tri = triangle(dt_us / static_cast<double>(period_us_) + 0.25);
  return yaw_min_deg_ + (yaw_max_deg_ - yaw_min_deg_) * tri;
}

void SearchPattern::delivered(std::int64_t now_us) noexcept {
  empty_stations_ = 0;
  since_us_ = now_us;
}

bool SearchPattern::timed_out(std::int64_t now_us) const noexcept {
  return station_timeout_us_ > 0 && since_us_ >= 0 && now_us - since_us_ >= station_timeout_us_;
}

bool SearchPattern::mark_empty() noexcept {
  if (++empty_stations_ >= station_count()) return true;
  station_ = (station_ + 1) % station_count();
  since_us_ = -1;
  ready_us_ = -1;  // the station's clock starts when the gantry has settled there
  return false;
}

}  // namespace grasp::control
