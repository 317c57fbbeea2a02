#pragma once
// Target selection among one frame's observations.
//   highest_logit  the paper's default
//   random         ablation: uniform over eligible observations (seeded, injectable RNG)
//   first          ablation: the first eligible observation in detector order
// Extension: a target lock with hysteresis. Once a target is chosen it is kept while a
// matching observation (same group, centre within match_radius) is present; another
// observation takes over only if its logit exceeds the locked one's by more than
// `margin` for `frames` consecutive frames, or once the locked target has been missing
// for `frames` consecutive frames (until then such a frame selects nothing). This stops the
// arm flipping between two boxes with similar logits, or to a look-alike when the target
// drops out of one frame.

#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

#include "grasp/control/types.hpp"

namespace grasp::control {

enum class SelectionStrategy : std::uint8_t { kHighestLogit = 0, kRandom, kFirst };
std::string_view to_string(SelectionStrategy s) noexcept;  // "highest_logit", "random", "first"
bool parse_selection_strategy(std::string_view text, SelectionStrategy& out) noexcept;

struct SelectionConfig {
  SelectionStrategy strategy = SelectionStrategy::kHighestLogit;
  std::uint64_t seed = 1;           // RNG seed for `random`
  bool lock_enabled = true;         // extension: hysteresis lock
  double lock_margin = 0.05;        // logit margin a challenger must exceed, [0, 1]
  int lock_frames = 3;              // consecutive frames the challenger must win, [1, 1000]
  double lock_match_radius = 0.15;  // centre distance to match the locked target, normalized (0, 1.5]
};

// SplitMix64: tiny, seedable, deterministic on every platform. Injectable into the
// selector so tests can script the `random` strategy.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed = 1) noexcept : s_(seed) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n); n > 0.
  std::uint32_t below(std::uint32_t n) noexcept { return static_cast<std::uint32_t>((next() >> 32) * n >> 32); }
  // Uniform in [0, 1).
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t s_;
};

// Which groups may be selected: bit g set = group g is unresolved and eligible.
using GroupMask = std::uint32_t;
inline constexpr std::size_t kMaxGroups = 32;

struct Selection {
  Observation target;
  std::uint32_t index = 0;  // index into the frame's items
  bool switched = false;    // the locked target changed this frame
};

class TargetSelector {
 public:
  explicit TargetSelector(const SelectionConfig& cfg) noexcept : cfg_(cfg), rng_(cfg.seed) {}

  // RT-safe. Picks the target for this frame among valid observations whose group bit
  // is set in `eligible`. Invalid (non-finite, out-of-image) observations are skipped.
  // nullopt when nothing is eligible (the lock is kept so a one-frame dropout does not
  // lose it; call reset() to drop it).
  std::optional<Selection> select(const DetectionFrame& frame, GroupMask eligible) noexcept;

  // RT-safe. Drop the lock (new search, new task).
  void reset() noexcept {
    locked_ = false;
    challenger_frames_ = 0;
    dropout_frames_ = 0;
  }

  // RT-safe. Move the locked target's remembered centre by (dx, dy) normalized image units:
  // where the arm's own motion since the last frame has moved it in the image, so the
  // match radius follows the target rather than the spot it used to be at.
  void shift_lock(double dx, double dy) noexcept {
    if (!locked_ || !std::isfinite(dx) || !std::isfinite(dy)) return;
    lock_.box.cx += dx;
    lock_.box.cy += dy;
  }

  // Replace the RNG, e.g. with a scripted seed in tests.
  void set_rng(const SplitMix64& rng) noexcept { rng_ = rng; }

  [[nodiscard]] bool locked() const noexcept { return locked_; }
  [[nodiscard]] const Observation& locked_target() const noexcept { return lock_; }
  [[nodiscard]] const SelectionConfig& config() const noexcept { return cfg_; }

 private:
  std::optional<std::uint32_t> base_pick(const DetectionFrame& frame, GroupMask eligible) noexcept;

  SelectionConfig cfg_;
  SplitMix64 rng_;
  bool locked_ = false;
  Observation lock_{};
  int challenger_frames_ = 0;
  int dropout_frames_ = 0;  // consecutive frames with candidates but without the locked target
};

}  // namespace grasp::control
