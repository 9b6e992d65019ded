// Leveling a start in motion (online/motion_leveling.hpp): a body that turns and accelerates,
// its specific force and the fixes' velocities made exactly from a known attitude; the fit must
// give that attitude back, where the mean specific force of the first second does not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "imunav/fusion/rotation.hpp"
#include "imunav/online/motion_leveling.hpp"

namespace {

using imunav::online::MotionLeveling;
using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.80665;

// A car in a curve at 20 m/s (yaw rate 0.12 rad/s, 2.4 m/s^2 centripetal) that also brakes at
// 1 m/s^2, on a road banked by 3 deg and climbing at 2 deg: the body's attitude at t is
// Rz(yaw0 + w t) Ry(pitch) Rx(roll).
struct Truth {
  double yaw0 = 40 * kDeg, w = 0.12, roll = 3 * kDeg, pitch = 2 * kDeg, v0 = 20, a = -1;
  Quat q_nb(double t) const { return imunav::fusion::quat_from_euler(roll, pitch, yaw0 + w * t); }
  double speed(double t) const { return v0 + a * t; }
  // Velocity along the body's forward axis projected on the level plane, climbing with the pitch.
  Vec3 v_n(double t) const {
    const double psi = yaw0 + w * t;
    return speed(t) * Vec3(std::cos(pitch) * std::cos(psi), std::cos(pitch) * std::sin(psi), -std::sin(pitch));
  }
  Vec3 a_n(double t) const {
    const double psi = yaw0 + w * t;
    const Vec3 along(std::cos(pitch) * std::cos(psi), std::cos(pitch) * std::sin(psi), -std::sin(pitch));
    const Vec3 turn(-std::cos(pitch) * std::sin(psi), std::cos(pitch) * std::cos(psi), 0.0);
    return a * along + speed(t) * w * turn;
  }
};

TEST(MotionLeveling, GivesBackTheAttitudeOfAnAcceleratingTurningStart) {
  const Truth tr;
  const double fs = 400, dt = 1 / fs;
  MotionLeveling<double> ml;
  ml.start(0);
  Vec3 f_mean = Vec3::Zero();
  int n_mean = 0;
  for (int k = 1; k <= static_cast<int>(5 * fs); ++k) {
    const double t = k * dt, tm = t - 0.5 * dt;  // the sample holds the interval (t - dt, t]
    const Quat q = tr.q_nb(tm);
    const Vec3 f_b = q.conjugate() * (tr.a_n(tm) - Vec3(0, 0, kG));
    const Vec3 w_b = q.conjugate() * Vec3(0, 0, tr.w);  // the turn about the navigation vertical
    ml.add_imu(f_b, w_b, static_cast<std::int64_t>(std::llround(t * 1e6)));
    if (t <= 1.0) {
      f_mean += f_b;
      ++n_mean;
    }
    if (k % static_cast<int>(fs / 10) == 0) ml.add_fix(static_cast<std::int64_t>(std::llround(t * 1e6)), tr.v_n(t), 0.05);
  }
  MotionLeveling<double>::Result r;
  ASSERT_TRUE(ml.solve(kG, 0.0, 0.0, r));
  // The attitude at the end of the window, and the start's through R_nbL.
  const Vec3 rpy = imunav::fusion::euler_from_quat(r.q_nb_now);
  const Vec3 rpy0 = imunav::fusion::euler_from_quat(Quat(r.R_nbL));
  EXPECT_NEAR(rpy.x(), tr.roll, 0.05 * kDeg);
  EXPECT_NEAR(rpy.y(), tr.pitch, 0.05 * kDeg);
  EXPECT_NEAR(std::remainder(rpy.z() - (tr.yaw0 + tr.w * 5.0), 2 * M_PI), 0.0, 0.1 * kDeg);
  EXPECT_NEAR(rpy0.x(), tr.roll, 0.05 * kDeg);
  EXPECT_NEAR(std::remainder(rpy0.z() - tr.yaw0, 2 * M_PI), 0.0, 0.1 * kDeg);
  EXPECT_LT(r.residual_rad, 0.05 * kDeg);
  EXPECT_GT(r.excitation, 5.0);
  // What the mean specific force of the first second makes of it: the centripetal acceleration
  // taken for a roll of about atan(2.4 / 9.8) = 14 deg.
  const Vec3 f = f_mean / n_mean;
  EXPECT_GT(std::abs(std::atan2(-f.y(), -f.z()) - tr.roll), 10 * kDeg);
}

// Fewer than three fixes, or fixes over less than 2 s, give no fit; a fix far off the motion
// makes a residual that refuses it.
TEST(MotionLeveling, RefusesTooFewFixesAShortSpanAndFixesThatContradictTheImu) {
  const Truth tr;
  MotionLeveling<double> ml;
  ml.start(0);
  MotionLeveling<double>::Result r;
  for (int k = 1; k <= 2000; ++k) {
    const double t = k / 400.0, tm = t - 0.5 / 400.0;
    const Quat q = tr.q_nb(tm);
    ml.add_imu(q.conjugate() * (tr.a_n(tm) - Vec3(0, 0, kG)), q.conjugate() * Vec3(0, 0, tr.w),
               static_cast<std::int64_t>(std::llround(t * 1e6)));
    if (k == 400 || k == 800 || k == 1000) ml.add_fix(static_cast<std::int64_t>(std::llround(t * 1e6)), tr.v_n(t), 0.05);
    if (k == 900) {
      EXPECT_FALSE(ml.solve(kG, 0.2, 0.0, r));  // two fixes
    }
  }
  EXPECT_EQ(ml.fixes(), 3);
  EXPECT_FALSE(ml.solve(kG, 0.2, 0.0, r));  // three, over 1.5 s
  // A fourth fix at 5 s makes the span and the fit holds; the same fix 21 m/s off is refused by
  // the residual.
  MotionLeveling<double> off = ml;
  ml.add_fix(5000000, tr.v_n(5.0), 0.05);
  ASSERT_TRUE(ml.solve(kG, 0.2, 0.0, r));
  EXPECT_LT(r.residual_rad, 0.05 * kDeg);
  off.add_fix(5000000, tr.v_n(5.0) + Vec3(15, -15, 0), 0.05);
  EXPECT_FALSE(off.solve(kG, 0.2, 0.0, r));
}

// The fit over 5 s of a truth at 400 Hz with fixes at fix_hz: an accelerometer bias ba_b added
// to the specific force and white noise of sigma_v on each fix's velocity components.
bool fit(const Truth& tr, double fix_hz, const Vec3& ba_b, double sigma_v, std::mt19937& rng, double sigma_ba,
         MotionLeveling<double>::Result& r) {
  std::normal_distribution<double> n01;
  MotionLeveling<double> ml;
  ml.start(0);
  const int per_fix = static_cast<int>(400 / fix_hz);
  for (int k = 1; k <= 2000; ++k) {
    const double t = k / 400.0, tm = t - 0.5 / 400.0;
    const Quat q = tr.q_nb(tm);
    ml.add_imu(q.conjugate() * (tr.a_n(tm) - Vec3(0, 0, kG)) + ba_b, q.conjugate() * Vec3(0, 0, tr.w),
               static_cast<std::int64_t>(std::llround(t * 1e6)));
    if (k % per_fix == 0)
      ml.add_fix(static_cast<std::int64_t>(std::llround(t * 1e6)),
                 tr.v_n(t) + sigma_v * Vec3(n01(rng), n01(rng), n01(rng)), sigma_v);
  }
  return ml.solve(kG, sigma_ba, 0.0, r);
}

// A straight pull-away at a constant acceleration: every beta lies along (a, 0, -g), and a
// rotation about that line (mostly a yaw) fits about as well as the truth. The sigma keeps the
// yaw from being taken (the alignment's 5 deg), where one over the sum of the horizontal levers
// (about 1,700 (m/s)^2 over the 50 pairs) claimed some 5 deg.
TEST(MotionLeveling, AStraightConstantAccelerationLeavesTheYawOpen) {
  Truth tr;
  tr.w = 0;
  tr.roll = 0;
  tr.v0 = 1;
  tr.a = 2;
  std::mt19937 rng(1);
  MotionLeveling<double>::Result r;
  ASSERT_TRUE(fit(tr, 10, Vec3::Zero(), 0.05, rng, 0.2, r));
  EXPECT_GT(r.excitation, 5.0);
  EXPECT_GT(r.sigma_yaw, 8 * kDeg);
  // The tilt is found all the same.
  const Vec3 rpy0 = imunav::fusion::euler_from_quat(Quat(r.R_nbL));
  EXPECT_NEAR(rpy0.y(), tr.pitch, 0.5 * kDeg);
}

// The sigma follows the errors: over 300 draws of fix noise and accelerometer bias (as the fit
// is told them), RMS yaw error / RMS sigma within 0.6-1.6 for the braking curve and for a
// pull-away in a gentle curve (0.05 rad/s).
TEST(MotionLeveling, TheYawSigmaFollowsTheErrors) {
  Truth curve;
  Truth pull_away;
  pull_away.w = 0.05;
  pull_away.roll = 0;
  pull_away.v0 = 2;
  pull_away.a = 1.5;
  for (const Truth& tr : {curve, pull_away}) {
    std::mt19937 rng(7);
    std::normal_distribution<double> n01;
    const double sigma_ba = 0.05, sigma_v = 0.1;
    double sq_err = 0, sq_sigma = 0;
    int n = 0;
    for (int trial = 0; trial < 300; ++trial) {
      const Vec3 ba = sigma_ba * Vec3(n01(rng), n01(rng), n01(rng));
      MotionLeveling<double>::Result r;
      ASSERT_TRUE(fit(tr, 5, ba, sigma_v, rng, sigma_ba, r));
      const double yaw0 = imunav::fusion::euler_from_quat(Quat(r.R_nbL)).z();
      sq_err += std::pow(std::remainder(yaw0 - tr.yaw0, 2 * M_PI), 2);
      sq_sigma += r.sigma_yaw * r.sigma_yaw;
      ++n;
    }
    const double ratio = std::sqrt(sq_err / sq_sigma);
    std::printf("[ motion fit ] turn %.2f rad/s: RMS yaw error / RMS sigma %.2f (RMS sigma %.2f deg)\n", tr.w, ratio,
                std::sqrt(sq_sigma / n) / kDeg);
    EXPECT_GT(ratio, 0.6) << "w " << tr.w << ", rms sigma " << std::sqrt(sq_sigma / n) / kDeg << " deg";
    EXPECT_LT(ratio, 1.6) << "w " << tr.w << ", rms sigma " << std::sqrt(sq_sigma / n) / kDeg << " deg";
  }
}

}  // namespace
