// Target selection strategies and the hysteresis lock.
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "grasp/control/selection.hpp"

namespace grasp::control {
namespace {

constexpr GroupMask kAll = ~GroupMask{0};

Observation obs(std::uint8_t group, double cx, double cy, double logit) {
  return Observation{group, Box{cx, cy, 0.1, 0.1}, logit};
}

DetectionFrame frame(std::initializer_list<Observation> items) {
  DetectionFrame f;
  f.capture_us = 0;
  for (const auto& o : items) f.push(o);
  return f;
}

SelectionConfig no_lock(SelectionStrategy s) {
  SelectionConfig c;
  c.strategy = s;
  c.lock_enabled = false;
  return c;
}

TEST(Selection, HighestLogitPicksMaxAmongEligible) {
  TargetSelector sel(no_lock(SelectionStrategy::kHighestLogit));
  const auto f = frame({obs(0, 0.2, 0.2, 0.4), obs(1, 0.5, 0.5, 0.9), obs(0, 0.8, 0.8, 0.6)});
  ASSERT_TRUE(sel.select(f, kAll));
  EXPECT_EQ(sel.select(f, kAll)->index, 1u);
  // Group 1 resolved: only group 0 is eligible.
  EXPECT_EQ(sel.select(f, GroupMask{1})->index, 2u);
}

TEST(Selection, HighestLogitSkipsNonFiniteAndOutOfImage) {
  TargetSelector sel(no_lock(SelectionStrategy::kHighestLogit));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto f = frame({obs(0, nan, 0.5, 0.99), obs(0, 0.5, 0.5, nan), obs(0, 3.0, 0.5, 0.95), obs(0, 0.4, 0.4, 0.3)});
  const auto s = sel.select(f, kAll);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 3u);
}

TEST(Selection, NothingEligibleGivesNullopt) {
  TargetSelector sel(no_lock(SelectionStrategy::kHighestLogit));
  EXPECT_FALSE(sel.select(frame({}), kAll));
  EXPECT_FALSE(sel.select(frame({obs(2, 0.5, 0.5, 0.9)}), GroupMask{0b011}));
}

TEST(Selection, FirstPicksEarliestEligible) {
  TargetSelector sel(no_lock(SelectionStrategy::kFirst));
  const auto f = frame({obs(1, 0.2, 0.2, 0.4), obs(0, 0.5, 0.5, 0.9), obs(0, 0.8, 0.8, 0.6)});
  EXPECT_EQ(sel.select(f, kAll)->index, 0u);
  EXPECT_EQ(sel.select(f, GroupMask{1})->index, 1u);
}

TEST(Selection, RandomIsSeededAndCoversAllCandidates) {
  const auto f = frame({obs(0, 0.2, 0.2, 0.4), obs(0, 0.5, 0.5, 0.9), obs(0, 0.8, 0.8, 0.6)});
  auto run = [&](std::uint64_t seed) {
    SelectionConfig c = no_lock(SelectionStrategy::kRandom);
    c.seed = seed;
    TargetSelector sel(c);
    std::vector<std::uint32_t> picks;
    picks.reserve(60);
    for (int i = 0; i < 60; ++i) picks.push_back(sel.select(f, kAll)->index);
    return picks;
  };
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);  // same seed, same sequence
  EXPECT_NE(a, c);  // another seed, another sequence
  EXPECT_EQ(std::set<std::uint32_t>(a.begin(), a.end()).size(), 3u);
}

TEST(Selection, InjectedRngDrivesRandomChoice) {
  const auto f = frame({obs(0, 0.2, 0.2, 0.4), obs(0, 0.5, 0.5, 0.9), obs(0, 0.8, 0.8, 0.6)});
  TargetSelector a(no_lock(SelectionStrategy::kRandom));
  TargetSelector b(no_lock(SelectionStrategy::kRandom));
  a.set_rng(SplitMix64(42));
  b.set_rng(SplitMix64(42));
  SplitMix64 expect(42);
  for (int i = 0; i < 20; ++i) {
    const std::uint32_t want = expect.below(3);
    EXPECT_EQ(a.select(f, kAll)->index, want);
    EXPECT_EQ(b.select(f, kAll)->index, want);
  }
}

SelectionConfig lock_cfg(double margin, int frames) {
  SelectionConfig c;
  c.lock_enabled = true;
  c.lock_margin = margin;
  c.lock_frames = frames;
  c.lock_match_radius = 0.1;
  return c;
}

TEST(SelectionLock, StaysOnLockedTargetWhenRivalIsWithinMargin) {
  TargetSelector sel(lock_cfg(0.1, 3));
  ASSERT_EQ(sel.select(frame({obs(0, 0.3, 0.5, 0.80), obs(0, 0.7, 0.5, 0.75)}), kAll)->index, 0u);
  // The rival now leads by 0.05 < margin, frame after frame: no flip.
  for (int i = 0; i < 10; ++i) {
    const auto s = sel.select(frame({obs(0, 0.7, 0.5, 0.85), obs(0, 0.31, 0.5, 0.80)}), kAll);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->index, 1u) << "frame " << i;
    EXPECT_FALSE(s->switched);
  }
}

TEST(SelectionLock, WithoutLockFlipsEveryFrame) {
  // The behaviour the lock exists to prevent.
  TargetSelector sel(no_lock(SelectionStrategy::kHighestLogit));
  EXPECT_EQ(sel.select(frame({obs(0, 0.3, 0.5, 0.80), obs(0, 0.7, 0.5, 0.79)}), kAll)->target.box.cx, 0.3);
  EXPECT_EQ(sel.select(frame({obs(0, 0.3, 0.5, 0.79), obs(0, 0.7, 0.5, 0.80)}), kAll)->target.box.cx, 0.7);
}

TEST(SelectionLock, SwitchesAfterRivalBeatsMarginForKFrames) {
  TargetSelector sel(lock_cfg(0.1, 3));
  sel.select(frame({obs(0, 0.3, 0.5, 0.60)}), kAll);
  const auto f = frame({obs(0, 0.3, 0.5, 0.60), obs(0, 0.7, 0.5, 0.90)});
  EXPECT_EQ(sel.select(f, kAll)->target.box.cx, 0.3);  // 1 frame
  EXPECT_EQ(sel.select(f, kAll)->target.box.cx, 0.3);  // 2 frames
  const auto s = sel.select(f, kAll);                  // 3 frames: switch
  EXPECT_EQ(s->target.box.cx, 0.7);
  EXPECT_TRUE(s->switched);
  EXPECT_EQ(sel.locked_target().box.cx, 0.7);
}

TEST(SelectionLock, RivalStreakResetsWhenItFallsBack) {
  TargetSelector sel(lock_cfg(0.1, 3));
  sel.select(frame({obs(0, 0.3, 0.5, 0.60)}), kAll);
  const auto strong = frame({obs(0, 0.3, 0.5, 0.60), obs(0, 0.7, 0.5, 0.90)});
  const auto weak = frame({obs(0, 0.3, 0.5, 0.60), obs(0, 0.7, 0.5, 0.65)});
  sel.select(strong, kAll);
  sel.select(strong, kAll);
  sel.select(weak, kAll);  // streak broken
  sel.select(strong, kAll);
  EXPECT_EQ(sel.select(strong, kAll)->target.box.cx, 0.3);
  EXPECT_EQ(sel.select(strong, kAll)->target.box.cx, 0.7);
}

TEST(SelectionLock, FollowsTargetAsItMovesAndMatchesByGroup) {
  TargetSelector sel(lock_cfg(0.1, 3));
  sel.select(frame({obs(1, 0.40, 0.5, 0.7)}), kAll);
  // A group-0 box at the locked position does not match a group-1 lock.
  const auto s = sel.select(frame({obs(0, 0.42, 0.5, 0.72), obs(1, 0.46, 0.5, 0.70)}), kAll);
  EXPECT_EQ(s->index, 1u);
  // The lock moved with it to 0.46, so 0.54 is still within the match radius.
  EXPECT_EQ(sel.select(frame({obs(1, 0.54, 0.5, 0.7), obs(1, 0.2, 0.5, 0.75)}), kAll)->target.box.cx, 0.54);
}

TEST(SelectionLock, LostTargetRelocksOnBestCandidateAfterLockFrames) {
  TargetSelector sel(lock_cfg(0.1, 3));
  sel.select(frame({obs(0, 0.3, 0.5, 0.9)}), kAll);
  const auto others = frame({obs(0, 0.8, 0.8, 0.5), obs(0, 0.9, 0.1, 0.6)});
  // Missing for 1 and 2 frames: no target (it may be back next frame), the lock is kept.
  EXPECT_FALSE(sel.select(others, kAll));
  EXPECT_FALSE(sel.select(others, kAll));
  EXPECT_EQ(sel.locked_target().box.cx, 0.3);
  const auto s = sel.select(others, kAll);  // missing for lock_frames = 3: relock
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 1u);
  EXPECT_TRUE(s->switched);
  EXPECT_TRUE(sel.locked());
}

TEST(SelectionLock, EmptyFrameKeepsLockUntilReset) {
  TargetSelector sel(lock_cfg(0.1, 3));
  sel.select(frame({obs(0, 0.3, 0.5, 0.6)}), kAll);
  EXPECT_FALSE(sel.select(frame({}), kAll));
  EXPECT_TRUE(sel.locked());
  EXPECT_EQ(sel.select(frame({obs(0, 0.8, 0.5, 0.9), obs(0, 0.32, 0.5, 0.6)}), kAll)->index, 1u);
  sel.reset();
  EXPECT_FALSE(sel.locked());
  EXPECT_EQ(sel.select(frame({obs(0, 0.8, 0.5, 0.9), obs(0, 0.32, 0.5, 0.6)}), kAll)->index, 0u);
}

TEST(SelectionStrategy, NamesRoundTrip) {
  for (auto s : {SelectionStrategy::kHighestLogit, SelectionStrategy::kRandom, SelectionStrategy::kFirst}) {
    SelectionStrategy out{};
    ASSERT_TRUE(parse_selection_strategy(to_string(s), out));
    EXPECT_EQ(out, s);
  }
  SelectionStrategy out{};
  EXPECT_FALSE(parse_selection_strategy("best", out));
}

TEST(SelectionLock, ShiftLockFollowsTheTargetWhereTheArmMovedIt) {
  SelectionConfig c;
  c.lock_match_radius = 0.1;
  TargetSelector sel(c);
  ASSERT_EQ(sel.select(frame({obs(0, 0.8, 0.5, 0.7)}), kAll)->target.box.cx, 0.8);
  // The arm turned toward it: the target is now near the centre, a look-alike sits where it was.
  const auto f = frame({obs(0, 0.78, 0.5, 0.9), obs(0, 0.52, 0.5, 0.6)});
  TargetSelector unshifted = sel;
  EXPECT_EQ(unshifted.select(f, kAll)->index, 0u);  // matches the old spot: the look-alike
  sel.shift_lock(-0.3, 0.0);
  EXPECT_EQ(sel.select(f, kAll)->index, 1u);
  sel.shift_lock(std::numeric_limits<double>::quiet_NaN(), 0.0);  // ignored
  EXPECT_NEAR(sel.locked_target().box.cx, 0.52, 1e-12);
}

TEST(SelectionLock, OneFrameDropoutDoesNotHandTheLockToALookAlike) {
  TargetSelector sel(lock_cfg(0.1, 3));
  ASSERT_EQ(sel.select(frame({obs(0, 0.5, 0.5, 0.7), obs(0, 0.85, 0.1, 0.6)}), kAll)->index, 0u);
  // The target is missed in one frame; the look-alike is not picked up in its place ...
  EXPECT_FALSE(sel.select(frame({obs(0, 0.85, 0.1, 0.6)}), kAll));
  // ... and the target, back the next frame, is still the lock.
  const auto s = sel.select(frame({obs(0, 0.85, 0.1, 0.6), obs(0, 0.52, 0.5, 0.65)}), kAll);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 1u);
  EXPECT_FALSE(s->switched);
}

}  // namespace
}  // namespace grasp::control
