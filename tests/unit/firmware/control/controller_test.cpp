// The paper's controller maths against hand-computed sequences.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "grasp/control/controller.hpp"

namespace grasp::control {
namespace {

constexpr double kEps = 1e-12;

TEST(Controller, HandComputedSequenceMatchesPaperFormulas) {
  // δ = 0.05, α = 0.5, g = 2, k_yaw = 10, k_pitch = 20, s_yaw = +1, s_pitch = -1.
  RpyController c(ControllerConfig{0.05, 0.5, 2.0, 10.0, 20.0, +1, -1});
  // Frame 1: b = (0.7, 0.52): e = (0.2, 0.02), ẽ = (0.2, 0), ē = (0.1, 0).
  RpyIncrement i = c.update(0.7, 0.52);
  EXPECT_NEAR(i.ex, 0.2, kEps);
  EXPECT_NEAR(i.ey, 0.02, kEps);
  EXPECT_NEAR(i.ex_db, 0.2, kEps);
  EXPECT_EQ(i.ey_db, 0.0);
  EXPECT_NEAR(i.ex_smooth, 0.1, kEps);
  EXPECT_NEAR(i.d_yaw_deg, 2.0, kEps);  // +1 · 2 · 10 · 0.1
  EXPECT_NEAR(i.d_pitch_deg, 0.0, kEps);
  EXPECT_EQ(i.d_roll_deg, 0.0);
  // Frame 2: b = (0.7, 0.3): ẽ = (0.2, -0.2), ē = (0.15, -0.1).
  i = c.update(0.7, 0.3);
  EXPECT_NEAR(i.ex_smooth, 0.15, kEps);
  EXPECT_NEAR(i.ey_smooth, -0.1, kEps);
  EXPECT_NEAR(i.d_yaw_deg, 3.0, kEps);    // 20 · 0.15
  EXPECT_NEAR(i.d_pitch_deg, 4.0, kEps);  // -1 · 40 · -0.1
  // Frame 3: b = centre: ẽ = 0, ē decays to (0.075, -0.05).
  i = c.update(0.5, 0.5);
  EXPECT_TRUE(i.inside_deadband());
  EXPECT_NEAR(i.d_yaw_deg, 1.5, kEps);
  EXPECT_NEAR(i.d_pitch_deg, 2.0, kEps);
  // Frame 4: b = (0.54, 0.9): ẽ = (0, 0.4), ē = (0.0375, 0.175).
  i = c.update(0.54, 0.9);
  EXPECT_NEAR(i.d_yaw_deg, 0.75, kEps);
  EXPECT_NEAR(i.d_pitch_deg, -7.0, kEps);
}

TEST(Controller, DeadbandSuppressesSmallErrors) {
  RpyController c(ControllerConfig{0.1, 0.0, 1.0, 10.0, 10.0, 1, 1});
  const RpyIncrement i = c.update(0.59, 0.41);
  EXPECT_TRUE(i.inside_deadband());
  EXPECT_EQ(i.d_yaw_deg, 0.0);
  EXPECT_EQ(i.d_pitch_deg, 0.0);
}

TEST(Controller, ErrorExactlyAtDeadbandPasses) {
  // Paper: ẽ = 0 only when |e| < δ; 0.25 is exact in binary so this tests the boundary.
  RpyController c(ControllerConfig{0.25, 0.0, 1.0, 4.0, 4.0, 1, 1});
  const RpyIncrement i = c.update(0.75, 0.25);
  EXPECT_EQ(i.ex_db, 0.25);
  EXPECT_EQ(i.ey_db, -0.25);
  EXPECT_EQ(i.d_yaw_deg, 1.0);
  EXPECT_EQ(i.d_pitch_deg, -1.0);
}

TEST(Controller, AlphaZeroIsPureProportional) {
  RpyController c(ControllerConfig{0.0, 0.0, 1.5, 10.0, 8.0, 1, 1});
  c.update(0.9, 0.9);
  const RpyIncrement i = c.update(0.6, 0.3);
  EXPECT_NEAR(i.d_yaw_deg, 1.5 * 10.0 * 0.1, kEps);
  EXPECT_NEAR(i.d_pitch_deg, 1.5 * 8.0 * -0.2, kEps);
}

TEST(Controller, HighAlphaConvergesGeometrically) {
  // Constant ẽ = 0.2 with α = 0.9: ē_t = 0.2 · (1 - 0.9^t).
  RpyController c(ControllerConfig{0.0, 0.9, 1.0, 1.0, 1.0, 1, 1});
  RpyIncrement i;
  for (int t = 1; t <= 10; ++t) {
    i = c.update(0.7, 0.5);
    EXPECT_NEAR(i.ex_smooth, 0.2 * (1.0 - std::pow(0.9, t)), 1e-12) << "t=" << t;
  }
}

TEST(Controller, AxisInversionFlipsSign) {
  RpyController pos(ControllerConfig{0.0, 0.0, 1.0, 10.0, 10.0, 1, 1});
  RpyController neg(ControllerConfig{0.0, 0.0, 1.0, 10.0, 10.0, -1, -1});
  const RpyIncrement a = pos.update(0.8, 0.1);
  const RpyIncrement b = neg.update(0.8, 0.1);
  EXPECT_NEAR(a.d_yaw_deg, 3.0, kEps);
  EXPECT_NEAR(b.d_yaw_deg, -3.0, kEps);
  EXPECT_NEAR(a.d_pitch_deg, -4.0, kEps);
  EXPECT_NEAR(b.d_pitch_deg, 4.0, kEps);
}

TEST(Controller, NonFiniteCentreIsNoDetectionAndLeavesStateAlone) {
  RpyController c(ControllerConfig{0.0, 0.5, 1.0, 10.0, 10.0, 1, 1});
  c.update(0.9, 0.5);  // ē_x = 0.2
  const RpyIncrement nan = c.update(std::numeric_limits<double>::quiet_NaN(), 0.5);
  const RpyIncrement inf = c.update(0.5, std::numeric_limits<double>::infinity());
  EXPECT_EQ(nan.d_yaw_deg, 0.0);
  EXPECT_EQ(inf.d_pitch_deg, 0.0);
  EXPECT_NEAR(c.smoothed_ex(), 0.2, kEps);
}

TEST(Controller, ResetForgetsSmoothedError) {
  RpyController c(ControllerConfig{0.0, 0.5, 1.0, 10.0, 10.0, 1, 1});
  c.update(0.9, 0.9);
  c.reset();
  const RpyIncrement i = c.update(0.7, 0.5);
  EXPECT_NEAR(i.ex_smooth, 0.1, kEps);
}

TEST(Controller, OneShotSkipsSmoothingAndKeepsState) {
  RpyController c(ControllerConfig{0.05, 0.9, 2.0, 10.0, 10.0, 1, 1});
  const RpyIncrement i = c.one_shot(0.8, 0.52);
  EXPECT_NEAR(i.d_yaw_deg, 2.0 * 10.0 * 0.3, kEps);
  EXPECT_EQ(i.d_pitch_deg, 0.0);
  EXPECT_EQ(c.smoothed_ex(), 0.0);
}

TEST(Proximity, AreaFractionAgainstThreshold) {
  EXPECT_NEAR(area_fraction(Box{0.5, 0.5, 0.5, 0.4}), 0.2, kEps);
  EXPECT_TRUE(is_close(Box{0.5, 0.5, 0.5, 0.4}, 0.2));
  EXPECT_FALSE(is_close(Box{0.5, 0.5, 0.5, 0.39}, 0.2));
  EXPECT_FALSE(is_close(Box{0.5, 0.5, std::numeric_limits<double>::quiet_NaN(), 1.0}, 0.01));
  EXPECT_FALSE(is_close(Box{0.5, 0.5, -1.0, -1.0}, 0.01));
}

TEST(Proximity, ObservationValidityRejectsGarbage) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(is_valid_observation(Observation{0, Box{0.5, 0.5, 0.1, 0.1}, 0.7}));
  EXPECT_TRUE(is_valid_observation(Observation{0, Box{0.0, 1.0, 1.0, 0.0}, 0.0}));
  EXPECT_FALSE(is_valid_observation(Observation{0, Box{nan, 0.5, 0.1, 0.1}, 0.7}));
  EXPECT_FALSE(is_valid_observation(Observation{0, Box{0.5, 0.5, 0.1, 0.1}, nan}));
  EXPECT_FALSE(is_valid_observation(Observation{0, Box{1e300, 0.5, 0.1, 0.1}, 0.7}));
  EXPECT_FALSE(is_valid_observation(Observation{0, Box{0.5, -0.01, 0.1, 0.1}, 0.7}));
  EXPECT_FALSE(is_valid_observation(Observation{0, Box{0.5, 0.5, 1.5, 0.1}, 0.7}));
}

}  // namespace
}  // namespace grasp::control
