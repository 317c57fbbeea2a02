#include "grasp/control/selection.hpp"

#include <cmath>

#include "grasp/control/controller.hpp"

namespace grasp::control {
namespace {

bool eligible_obs(const Observation& o, GroupMask eligible) noexcept {
  return o.group < kMaxGroups && ((eligible >> o.group) & 1u) != 0 && is_valid_observation(o);
}

double centre_distance(const Box& a, const Box& b) noexcept { return std::hypot(a.cx - b.cx, a.cy - b.cy); }

}  // namespace

std::string_view to_string(SelectionStrategy s) noexcept {
  switch (s) {
    case SelectionStrategy::kHighestLogit:
      return "highest_logit";
    case SelectionStrategy::kRandom:
      return "random";
    case SelectionStrategy::kFirst:
      return "first";
  }
  return "?";
}

bool parse_selection_strategy(std::string_view text, SelectionStrategy& out) noexcept {
  for (auto s : {SelectionStrategy::kHighestLogit, SelectionStrategy::kRandom, SelectionStrategy::kFirst}) {
    if (to_string(s) == text) {
      out = s;
      return true;
    }
  }
  return false;
}

std::optional<std::uint32_t> TargetSelector::base_pick(const DetectionFrame& frame, GroupMask eligible) noexcept {
  const std::uint32_t n = frame.count < kMaxObservations ? frame.count : kMaxObservations;
  std::optional<std::uint32_t> best;
  std::uint32_t eligible_count = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Observation& o = frame.items[i];
    if (!eligible_obs(o, eligible)) continue;
    ++eligible_count;
    switch (cfg_.strategy) {
      case SelectionStrategy::kFirst:
        return i;
      case SelectionStrategy::kHighestLogit:
        // Strictly greater: ties go to the earlier observation, deterministically.
        if (!best || o.logit > frame.items[*best].logit) best = i;
        break;
      case SelectionStrategy::kRandom:
        break;
    }
  }
  if (cfg_.strategy != SelectionStrategy::kRandom || eligible_count == 0) return best;
  std::uint32_t k = rng_.below(eligible_count);
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!eligible_obs(frame.items[i], eligible)) continue;
    if (k-- == 0) return i;
  }
  return std::nullopt;
}

std::optional<Selection> TargetSelector::select(const DetectionFrame& frame, GroupMask eligible) noexcept {
  const std::uint32_t n = frame.count < kMaxObservations ? frame.count : kMaxObservations;

  if (cfg_.lock_enabled && locked_) {
    // Track the locked target: same group, nearest centre within the match radius.
    std::optional<std::uint32_t> match;
    double match_dist = 0.0;
    for (std::uint32_t i = 0; i < n; ++i) {
      const Observation& o = frame.items[i];
      if (!eligible_obs(o, eligible) || o.group != lock_.group) continue;
      const double d = centre_distance(o.box, lock_.box);
      if (d <= cfg_.lock_match_radius && (!match || d < match_dist)) {
        match = i;
        match_dist = d;
      }
    }
    if (match) {
      // The strongest other observation challenges the lock.
      std::optional<std::uint32_t> challenger;
      for (std::uint32_t i = 0; i < n; ++i) {
        if (i == *match || !eligible_obs(frame.items[i], eligible)) continue;
        if (!challenger || frame.items[i].logit > frame.items[*challenger].logit) challenger = i;
      }
      const Observation& held = frame.items[*match];
      if (challenger && frame.items[*challenger].logit > held.logit + cfg_.lock_margin) {
        if (++challenger_frames_ >= cfg_.lock_frames) {
          challenger_frames_ = 0;
          lock_ = frame.items[*challenger];
          return Selection{lock_, *challenger, true};
        }
      } else {
        challenger_frames_ = 0;
      }
      lock_ = held;  // follow the target as it moves in the image
      dropout_frames_ = 0;
      return Selection{lock_, *match, false};
    }
    // The locked target is missing from this frame (a detector miss, a moment of occlusion).
    // Another box takes over only once the target has been missing for lock_frames frames in a
    // row; until then this frame has no target, so a one-frame dropout cannot hand the arm to
    // a look-alike.
    if (base_pick(frame, eligible) && ++dropout_frames_ < cfg_.lock_frames) return std::nullopt;
  }
  dropout_frames_ = 0;

  const auto pick = base_pick(frame, eligible);
  if (!pick) return std::nullopt;
  const bool switched = cfg_.lock_enabled && locked_;
  if (cfg_.lock_enabled) {
    locked_ = true;
    lock_ = frame.items[*pick];
    challenger_frames_ = 0;
  }
  return Selection{frame.items[*pick], *pick, switched};
}

}  // namespace grasp::control
