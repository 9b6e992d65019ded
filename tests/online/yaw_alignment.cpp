// The in-motion heading alignment's yaw fit (online/yaw_alignment.hpp): the Procrustes yaw of
// velocity increments b_k = Rz(psi) a_k + e_k, and its 1-sigma; the chord's mean yaw.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "imunav/online/yaw_alignment.hpp"

namespace {

using imunav::online::YawFromVelocityIncrements;
using Vec2 = Eigen::Vector2d;
constexpr double kDeg = M_PI / 180.0;

Vec2 rotate(double psi, const Vec2& a) {
  return {std::cos(psi) * a.x() - std::sin(psi) * a.y(), std::sin(psi) * a.x() + std::cos(psi) * a.y()};
}

// Over many runs of 20 pairs with 0.5 m/s increments and 0.1 m/s noise, the fitted yaw is
// unbiased and its spread is what sigma_yaw() says (normalised error RMS within 0.8 .. 1.25).
TEST(YawFromVelocityIncrements, FitsTheRotationAndItsSigmaMatchesTheSpread) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double psi = 123.0 * kDeg;
  double sum_z2 = 0, sum_err = 0;
  const int runs = 2000;
  for (int r = 0; r < runs; ++r) {
    YawFromVelocityIncrements<double> fit;
    for (int k = 0; k < 20; ++k) {
      const Vec2 a = 0.5 * Vec2(std::cos(0.3 * k + r), std::sin(0.3 * k + r));
      fit.add(a, rotate(psi, a) + 0.1 * Vec2(n01(rng), n01(rng)));
    }
    const double err = std::remainder(fit.yaw() - psi, 2 * M_PI);
    sum_err += err;
    sum_z2 += std::pow(err / fit.sigma_yaw(), 2);
  }
  EXPECT_NEAR(sum_err / runs, 0.0, 0.2 * kDeg);
  const double z_rms = std::sqrt(sum_z2 / runs);
  EXPECT_GT(z_rms, 0.8);
  EXPECT_LT(z_rms, 1.25);
}

// A hovering drone: the GNSS velocity jitters by a few cm/s while the inertial increments are
// nearly zero. However many such pairs (and however large their summed "excitation"), they
// carry no yaw: the sigma must stay large (it used to fall as 1/sqrt(2n), 3.6 deg after 124
// pairs, and the alignment took a random heading while the drone hovered).
TEST(YawFromVelocityIncrements, NoiseOnOneSideGivesNoHeading) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  YawFromVelocityIncrements<double> fit;
  for (int k = 0; k < 400; ++k) fit.add(0.002 * Vec2(n01(rng), n01(rng)), 0.07 * Vec2(n01(rng), n01(rng)));
  EXPECT_GT(fit.excitation(), 1.0);  // the alignment's excitation threshold would pass
  EXPECT_GT(fit.sigma_yaw(), 30.0 * kDeg);
  // And the other way round: the inertial system drifts (an accelerometer bias), the receiver is still.
  YawFromVelocityIncrements<double> drift;
  for (int k = 0; k < 400; ++k) drift.add(Vec2(0.05, 0.02) + 0.002 * Vec2(n01(rng), n01(rng)), 0.002 * Vec2(n01(rng), n01(rng)));
  EXPECT_GT(drift.sigma_yaw(), 30.0 * kDeg);
}

TEST(YawFromVelocityIncrements, ExactIncrementsGiveTheYawAndAZeroSigma) {
  YawFromVelocityIncrements<double> fit;
  EXPECT_GT(fit.sigma_yaw(), 3.0);  // nothing yet: pi
  const double psi = -75.0 * kDeg;
  const std::vector<Vec2> a = {{1, 0}, {0.5, 0.2}, {-0.3, 0.8}};
  for (const Vec2& x : a) fit.add(x, rotate(psi, x));
  EXPECT_EQ(fit.pairs(), 3);
  EXPECT_NEAR(fit.yaw(), psi, 1e-12);
  EXPECT_LT(fit.sigma_yaw(), 1e-6);
}

// The chord's mean yaw (MeanYaw): turning what was added turns the mean by as much and keeps
// the spread; yaws either side of +-180 deg average across it.
TEST(MeanYaw, TurnsWithTheFrameAndAveragesAcrossTheWrap) {
  imunav::online::MeanYaw<double> m;
  m.start(170.0 * kDeg);
  m.add(-170.0 * kDeg);
  m.add(176.0 * kDeg);
  EXPECT_NEAR(std::remainder(m.mean_yaw() - 178.6533 * kDeg, 2 * M_PI), 0.0, 0.001 * kDeg);
  const double r = m.resultant();
  EXPECT_LT(r, 1.0);
  m.turn(-100.0 * kDeg);
  EXPECT_NEAR(std::remainder(m.mean_yaw() - 78.6533 * kDeg, 2 * M_PI), 0.0, 0.001 * kDeg);
  EXPECT_NEAR(m.resultant(), r, 1e-12);
  m.add(78.6533 * kDeg);  // a yaw at the mean leaves it there
  EXPECT_NEAR(std::remainder(m.mean_yaw() - 78.6533 * kDeg, 2 * M_PI), 0.0, 0.001 * kDeg);
}

}  // namespace
