// The optional IMU scale-factor states (layout ScaleFactors) on an IMU with scale errors:
// Monte Carlo consistency (NEES) of the 27-state filter, and what the 22-state filter makes of
// the same samples.
//
// Truth: the Combined test route (60 s: banked turns both ways, climb and descent, speed
// changes), exact IMU averages at 100 Hz. Each run draws constant relative scale errors
// k_g ~ N(0, 1 %), k_a ~ N(0, 0.5 %) per axis and constant biases, and measures
//   w_meas = (w + b_g) / (1 - k_g) + n_g,   f_meas = (f + b_a) / (1 - k_a) + n_a
// (the filter's model w = (1 - k_g) w_meas - b_g holds exactly, so the NEES is exact up to the
// EKF linearisation). GNSS position and velocity at 1 Hz for the first 35 s, then a 25 s outage
// through the last turns; no magnetometer: in the outage the heading rests on the gyro alone,
// where a scale error turns straight into heading and position.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "imunav/fusion/filter.hpp"
#include "imunav/sim/trajectory.hpp"

namespace {

namespace fu = imunav::fusion;
namespace S = imunav::fusion::State;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using SF = fu::ScaleFactors;

constexpr double kDeg = M_PI / 180.0;
constexpr double kFs = 100.0;
constexpr int kRuns = 100;
constexpr int kGnssEvery = 100;  // 1 Hz
constexpr double kOutageFrom = 35;  // s after the start: no fix after it
constexpr double kSigmaGyro = 3e-3, kSigmaAccel = 3e-2;          // per sample
constexpr double kSigmaGyroBias = 2e-3, kSigmaAccelBias = 5e-2;  // rad/s, m/s^2
constexpr double kSigmaGyroScale = 0.01, kSigmaAccelScale = 0.005;
const Vector3d kSigmaPos(1.0, 1.0, 2.0), kSigmaVel(0.1, 0.1, 0.2);
const Vector3d kSigmaAtt(0.5 * kDeg, 0.5 * kDeg, 2 * kDeg);

Vector3d normal3(std::mt19937_64& rng, double sigma) {
  std::normal_distribution<double> n(0, sigma);
  const double a = n(rng), b = n(rng), c = n(rng);
  return Vector3d(a, b, c);
}
Vector3d normal3(std::mt19937_64& rng, const Vector3d& sigma) {
  return normal3(rng, 1.0).cwiseProduct(sigma);
}

fu::FilterParams<double> params() {
  fu::FilterParams<double> p;
  p.imu_sample_rate_hz = kFs;
  p.gravity.g0_n = Vector3d(0, 0, 9.80);
  p.noise.gyroscope_noise.setConstant(kSigmaGyro * kSigmaGyro);
  p.noise.accelerometer_noise.setConstant(kSigmaAccel * kSigmaAccel);
  p.noise.gyroscope_bias_noise.setConstant(1e-16);  // constant biases (see consistency.cpp)
  p.noise.accelerometer_bias_noise.setConstant(1e-13);
  p.scale_noise.gyroscope_scale_noise.setConstant(1e-16);
  p.scale_noise.accelerometer_scale_noise.setConstant(1e-16);
  return p;
}

template <class B, class V, class P>
double block_nees(const V& dx, const P& Pm) {
  const Eigen::Matrix<double, B::err_dim, 1> e = fu::err<B>(dx);
  const Eigen::Matrix<double, B::err_dim, B::err_dim> Pb = fu::cov<B, B>(Pm);
  return e.dot(Pb.ldlt().solve(e));
}

struct Result {
  // Averages over runs at the last epoch (60 s) for the 27-state filter.
  double nees_att = 0, nees_pos = 0, nees_vel = 0, nees_kg = 0, nees_ka = 0;
  // Over every second of the outage: the attitude NEES of both filters, their RMS yaw error
  // (deg) and horizontal position error (m).
  double anees_att27 = 0, anees_att22 = 0, yaw_rms27 = 0, yaw_rms22 = 0, pos_rms27 = 0, pos_rms22 = 0;
  long n = 0;
  int rejected = 0;
};

Result run() {
  const imunav::sim::Trajectory traj = imunav::sim::test_route(imunav::sim::TestRoute::Combined);
  const fu::FilterParams<double> p = params();
  const std::vector<imunav::sim::ImuTruthSample> imu = imunav::sim::exact_imu(traj, kFs, p.gravity);
  const Matrix3d R_pos = kSigmaPos.array().square().matrix().asDiagonal();
  const Matrix3d R_vel = kSigmaVel.array().square().matrix().asDiagonal();
  const Vector3d l_b(0.3, -0.1, -0.5);
  std::mt19937_64 rng(0x5ca1e);
  Result res;
  for (int run = 0; run < kRuns; ++run) {
    const Vector3d k_g = normal3(rng, kSigmaGyroScale), k_a = normal3(rng, kSigmaAccelScale);
    const Vector3d b_g = normal3(rng, kSigmaGyroBias), b_a = normal3(rng, kSigmaAccelBias);
    const imunav::sim::TrajectoryPoint pt0 = traj.at(traj.start_time());
    fu::NominalVectorOf<double, SF> x0 = fu::NominalVectorOf<double, SF>::Zero();
    fu::seg<S::Orientation>(x0) = fu::vec_from_quat<double>(pt0.q_nb);
    fu::seg<S::Position>(x0) = pt0.p_n;
    fu::seg<S::Velocity>(x0) = pt0.v_n;
    fu::seg<S::GeomagneticField>(x0) = Vector3d(20, 2, 45);
    fu::ErrorVectorOf<double, SF> d0 = fu::ErrorVectorOf<double, SF>::Zero(), sd;
    fu::err<S::Orientation>(d0) = normal3(rng, kSigmaAtt);
    fu::err<S::Position>(d0) = normal3(rng, Vector3d(2, 2, 3));
    fu::err<S::Velocity>(d0) = normal3(rng, 0.3);
    fu::inject_error(x0, d0);
    fu::err<S::Orientation>(sd) = kSigmaAtt;
    fu::err<S::Position>(sd) = Vector3d(2, 2, 3);
    fu::err<S::Velocity>(sd).setConstant(0.3);
    fu::err<S::DeltaAngleBias>(sd).setConstant(kSigmaGyroBias / kFs);
    fu::err<S::DeltaVelocityBias>(sd).setConstant(kSigmaAccelBias / kFs);
    fu::err<S::GeomagneticField>(sd).setConstant(1.0);
    fu::err<S::MagnetometerBias>(sd).setConstant(1.0);
    fu::err<S::GyroscopeScale>(sd).setConstant(kSigmaGyroScale);
    fu::err<S::AccelerometerScale>(sd).setConstant(kSigmaAccelScale);
    const fu::ErrorCovarianceOf<double, SF> P0 = sd.array().square().matrix().asDiagonal();

    fu::ErrorStateFilter<double, SF> f27(p);
    fu::ErrorStateFilter<double> f22(p);
    EXPECT_TRUE(f27.set_state(x0));
    EXPECT_TRUE(f27.set_error_covariance(P0));
    EXPECT_TRUE(f22.set_state(x0.head<fu::kNominalDim>()));
    EXPECT_TRUE(f22.set_error_covariance(P0.topLeftCorner<fu::kErrorDim, fu::kErrorDim>()));

    double t_prev = traj.start_time();
    for (std::size_t k = 0; k < imu.size(); ++k) {
      const imunav::sim::ImuTruthSample& s = imu[k];
      const Vector3d w_meas = (s.w_b + b_g).cwiseQuotient(Vector3d::Ones() - k_g) + normal3(rng, kSigmaGyro);
      const Vector3d f_meas = (s.f_b + b_a).cwiseQuotient(Vector3d::Ones() - k_a) + normal3(rng, kSigmaAccel);
      const double dt = s.t - t_prev;
      t_prev = s.t;
      EXPECT_TRUE(f27.predict(f_meas, w_meas, dt));
      EXPECT_TRUE(f22.predict(f_meas, w_meas, dt));
      const int n = static_cast<int>(k) + 1;
      if (n % kGnssEvery != 0) continue;
      const imunav::sim::TrajectoryPoint tp = traj.at(s.t);
      const Matrix3d R_nb = tp.q_nb.toRotationMatrix();
      const bool outage = s.t - traj.start_time() > kOutageFrom;
      if (!outage) {
        const Vector3d z_p = tp.p_n + R_nb * l_b + normal3(rng, kSigmaPos);
        const Vector3d z_v = tp.v_n + R_nb * tp.w_b.cross(l_b) + normal3(rng, kSigmaVel);
        res.rejected += !f27.fuse_gnss_position(z_p, R_pos, l_b).accepted();
        res.rejected += !f27.fuse_gnss_velocity(z_v, R_vel, l_b).accepted();
        f22.fuse_gnss_position(z_p, R_pos, l_b);
        f22.fuse_gnss_velocity(z_v, R_vel, l_b);
      }

      fu::NominalVectorOf<double, SF> truth = x0;
      fu::seg<S::Orientation>(truth) = fu::vec_from_quat<double>(tp.q_nb);
      fu::seg<S::Position>(truth) = tp.p_n;
      fu::seg<S::Velocity>(truth) = tp.v_n;
      fu::seg<S::DeltaAngleBias>(truth) = b_g / kFs;
      fu::seg<S::DeltaVelocityBias>(truth) = b_a / kFs;
      fu::seg<S::GeomagneticField>(truth) = fu::seg<S::GeomagneticField>(f27.state());
      fu::seg<S::MagnetometerBias>(truth) = fu::seg<S::MagnetometerBias>(f27.state());
      fu::seg<S::GyroscopeScale>(truth) = k_g;
      fu::seg<S::AccelerometerScale>(truth) = k_a;
      const fu::ErrorVectorOf<double, SF> dx27 = fu::state_difference(truth, f27.state());
      const fu::NominalVector<double> truth22 = truth.head<fu::kNominalDim>();
      const fu::ErrorVector<double> dx22 = fu::state_difference(truth22, f22.state());
      if (n == static_cast<int>(imu.size()) / kGnssEvery * kGnssEvery) {
        const auto& P = f27.error_covariance();
        res.nees_att += block_nees<S::Orientation>(dx27, P) / kRuns;
        res.nees_pos += block_nees<S::Position>(dx27, P) / kRuns;
        res.nees_vel += block_nees<S::Velocity>(dx27, P) / kRuns;
        res.nees_kg += block_nees<S::GyroscopeScale>(dx27, P) / kRuns;
        res.nees_ka += block_nees<S::AccelerometerScale>(dx27, P) / kRuns;
      }
      if (!outage) continue;
      res.anees_att27 += block_nees<S::Orientation>(dx27, f27.error_covariance());
      res.anees_att22 += block_nees<S::Orientation>(dx22, f22.error_covariance());
      // Yaw error: the nav-frame z part of the attitude error (R_nb dtheta_b).
      const double yaw27 = (R_nb * fu::err<S::Orientation>(dx27))(2), yaw22 = (R_nb * fu::err<S::Orientation>(dx22))(2);
      res.yaw_rms27 += yaw27 * yaw27;
      res.yaw_rms22 += yaw22 * yaw22;
      res.pos_rms27 += Vector3d(fu::err<S::Position>(dx27)).head<2>().squaredNorm();
      res.pos_rms22 += Vector3d(fu::err<S::Position>(dx22)).head<2>().squaredNorm();
      ++res.n;
    }
  }
  res.anees_att27 /= res.n;
  res.anees_att22 /= res.n;
  res.yaw_rms27 = std::sqrt(res.yaw_rms27 / res.n) / kDeg;
  res.yaw_rms22 = std::sqrt(res.yaw_rms22 / res.n) / kDeg;
  res.pos_rms27 = std::sqrt(res.pos_rms27 / res.n);
  res.pos_rms22 = std::sqrt(res.pos_rms22 / res.n);
  return res;
}

const Result& result() {
  static const Result r = run();
  return r;
}

// 99 % bounds of the average of 100 chi-square(3) draws: 2.43 .. 3.67 (Wilson-Hilferty).
constexpr double kLo = 2.43, kHi = 3.67;

TEST(ScaleFactorStates, TheTwentySevenStateFilterIsConsistentOnAnImuWithScaleErrors) {
  const Result& r = result();
  std::printf("[ NEES     ] at 60 s over %d runs: attitude %.3f, position %.3f, velocity %.3f, gyro scale %.3f, "
              "accel scale %.3f (99 %% bounds %.2f .. %.2f)\n",
              kRuns, r.nees_att, r.nees_pos, r.nees_vel, r.nees_kg, r.nees_ka, kLo, kHi);
  EXPECT_EQ(r.rejected, 0);
  for (double v : {r.nees_att, r.nees_pos, r.nees_vel, r.nees_kg, r.nees_ka}) {
    EXPECT_GT(v, kLo);
    EXPECT_LT(v, kHi);
  }
}

TEST(ScaleFactorStates, TheyHoldTheHeadingTheTwentyTwoStatesLoseToTheScaleErrors) {
  const Result& r = result();
  std::printf("[ 22 vs 27 ] in the outage: attitude ANEES %.2f vs %.2f, yaw RMS %.3f vs %.3f deg, horizontal RMS %.3f "
              "vs %.3f m\n",
              r.anees_att22, r.anees_att27, r.yaw_rms22, r.yaw_rms27, r.pos_rms22, r.pos_rms27);
  // The 22-state filter cannot represent the scale errors: it is over-confident in attitude
  // and its yaw and position drift faster in the outage; the 27-state one stays consistent.
  // Measured: ANEES 38.4 against 3.1, yaw 2.21 -> 1.79 deg, horizontal 25.4 -> 18.7 m.
  EXPECT_GT(r.anees_att22, 4 * r.anees_att27);
  EXPECT_LT(r.yaw_rms27, 0.9 * r.yaw_rms22);
  EXPECT_LT(r.pos_rms27, 0.85 * r.pos_rms22);
  EXPECT_GT(r.anees_att27, 2.7);
  EXPECT_LT(r.anees_att27, 3.6);
}

}  // namespace
