// Monte Carlo consistency (NEES / NIS) of the error-state filter.
//
// Truth: the Combined test route (60 s, coordinated banked turns both ways, climb and
// descent, speed changes, a coning sway), exact IMU averages at fs = 100 Hz. Each run:
//   w_meas = w_b + b_g + n_g,  n_g ~ N(0, GyroscopeNoise) per sample and axis
//   f_meas = f_b + b_a + n_a,  n_a ~ N(0, AccelerometerNoise)
//   b_g = fs b_dtheta, b_a = fs b_dvel: constant, drawn from the initial bias covariance;
//   b_m (hard iron) constant, drawn from its initial covariance; m_n = (20, 1.9, 45) uT.
//   GNSS antenna position and velocity at 1 Hz (lever arm l_b), white noise of known sigma;
//   magnetometer R_nb^T m_n + b_m + n_m at 10 Hz. No gating.
// The filter starts at the truth (+) a draw from its initial covariance P0 (the biases at 0).
// The bias random walks of the filter are tiny (against the posterior variances) but nonzero.
// Error in the filter's own coordinates: dx = x_true (-) x_est (update.hpp
// state_difference: body-frame attitude error boxminus(q_true, q_est)).
// If the filter is consistent, the sum over N runs of dx_B^T P_BB^-1 dx_B for a block B of
// dimension d is chi-square with N d degrees of freedom; we check the run average against
// the two-sided 99 % bounds chi2(N d, 0.005)/N .. chi2(N d, 0.995)/N at several epochs.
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
using imunav::sim::ImuTruthSample;
using imunav::sim::Trajectory;
using imunav::sim::TrajectoryPoint;

constexpr double kDeg = M_PI / 180.0;
constexpr double kFs = 100.0;          // IMU rate, Hz
constexpr int kRuns = 200;             // ~2 s in Release
constexpr int kMagEvery = 10;          // IMU samples per magnetometer sample (10 Hz)
constexpr int kGnssEvery = 100;        // IMU samples per GNSS fix (1 Hz)
constexpr unsigned long long kSeed = 0x5eed2024;

// Sensor errors (per sample / per measurement, 1 sigma).
constexpr double kSigmaGyro = 3e-3;      // rad/s per sample (= 3e-4 rad/s/sqrt(Hz) at 100 Hz)
constexpr double kSigmaAccel = 3e-2;     // m/s^2 per sample
constexpr double kSigmaGyroBias = 2e-3;  // rad/s
constexpr double kSigmaAccelBias = 5e-2; // m/s^2
constexpr double kSigmaMag = 0.5;        // uT
const Vector3d kSigmaGnssPos(1.0, 1.0, 2.0);     // m
const Vector3d kSigmaGnssVel(0.1, 0.1, 0.2);     // m/s
const Vector3d kLever_b(0.3, -0.1, -0.5);        // GNSS antenna in the body frame, m
const Vector3d kField_n(20, 1.9, 45);            // uT

// Initial 1-sigma of the filter (and of the perturbation of its initial state).
struct InitialSigma {
  // Attitude: small enough for the EKF linearisation (see the note at the end of the file).
  Vector3d att{0.5 * kDeg, 0.5 * kDeg, 2 * kDeg};  // rad
  Vector3d pos{2, 2, 3};                      // m
  Vector3d vel{0.3, 0.3, 0.3};                // m/s
  Vector3d b_dtheta = Vector3d::Constant(kSigmaGyroBias / kFs);  // rad per sample
  Vector3d b_dvel = Vector3d::Constant(kSigmaAccelBias / kFs);   // m/s per sample
  Vector3d field = Vector3d::Constant(1.0);                      // uT
  Vector3d mag_bias = Vector3d::Constant(2.0);                   // uT
};

fu::Gravity<double> test_gravity() {
  fu::Gravity<double> g;
  g.g0_n = Vector3d(0, 0, 9.80);
  g.gradient = Vector3d(-1.54e-6, -1.54e-6, 3.086e-6);
  return g;
}

fu::FilterParams<double> filter_params() {
  fu::FilterParams<double> p;
  p.imu_sample_rate_hz = kFs;
  p.gravity = test_gravity();
  p.noise.gyroscope_noise.setConstant(kSigmaGyro * kSigmaGyro);
  p.noise.accelerometer_noise.setConstant(kSigmaAccel * kSigmaAccel);
  // Constant biases and field: the random walks must be small against the POSTERIOR
  // variances, not only against P0. Per-sample increments are variance / fs^2 for the IMU
  // biases (60 s: 6e-17 rad^2 and 6e-14 (m/s)^2, against posteriors of ~1e-12 and ~2e-9)
  // and the variance itself for m_n and b_m (6e-6 uT^2 against ~1e-2).
  // (With 1e-12 and 1e-9, i.e. walks of ~50 % and ~25 % of the posterior, the bias NEES
  // falls to ~2.2 of 3 by 60 s in 500 runs: the filter's own, intended, conservatism.)
  p.noise.gyroscope_bias_noise.setConstant(1e-16);
  p.noise.accelerometer_bias_noise.setConstant(1e-13);
  p.noise.geomagnetic_vector_noise.setConstant(1e-9);
  p.noise.magnetometer_bias_noise.setConstant(1e-9);
  return p;
}

fu::ErrorCovariance<double> initial_covariance(const InitialSigma& s) {
  fu::ErrorVector<double> sd;
  fu::err<S::Orientation>(sd) = s.att;
  fu::err<S::Position>(sd) = s.pos;
  fu::err<S::Velocity>(sd) = s.vel;
  fu::err<S::DeltaAngleBias>(sd) = s.b_dtheta;
  fu::err<S::DeltaVelocityBias>(sd) = s.b_dvel;
  fu::err<S::GeomagneticField>(sd) = s.field;
  fu::err<S::MagnetometerBias>(sd) = s.mag_bias;
  return sd.array().square().matrix().asDiagonal();
}

Vector3d normal3(std::mt19937_64& rng, const Vector3d& sigma) {
  std::normal_distribution<double> N01(0, 1);
  const double a = N01(rng), b = N01(rng), c = N01(rng);
  return sigma.cwiseProduct(Vector3d(a, b, c));
}

fu::NominalVector<double> nominal(const TrajectoryPoint& pt, const Vector3d& b_dtheta, const Vector3d& b_dvel,
                                  const Vector3d& m_n, const Vector3d& b_m) {
  fu::NominalVector<double> x;
  fu::seg<S::Orientation>(x) = fu::vec_from_quat<double>(pt.q_nb);
  fu::seg<S::Position>(x) = pt.p_n;
  fu::seg<S::Velocity>(x) = pt.v_n;
  fu::seg<S::DeltaAngleBias>(x) = b_dtheta;
  fu::seg<S::DeltaVelocityBias>(x) = b_dvel;
  fu::seg<S::GeomagneticField>(x) = m_n;
  fu::seg<S::MagnetometerBias>(x) = b_m;
  return x;
}

// dx^T P^-1 dx of one block (LDLT: P is symmetric positive definite).
template <class B>
double block_nees(const fu::ErrorVector<double>& dx, const fu::ErrorCovariance<double>& P) {
  const Eigen::Matrix<double, B::err_dim, 1> e = fu::err<B>(dx);
  const Eigen::Matrix<double, B::err_dim, B::err_dim> Pb = fu::cov<B, B>(P);
  return e.dot(Pb.ldlt().solve(e));
}

constexpr int kEpochSeconds[] = {1, 5, 15, 30, 45, 60};
constexpr int kEpochs = sizeof(kEpochSeconds) / sizeof(kEpochSeconds[0]);
enum Block { kAtt, kPos, kVel, kGyroBias, kAccelBias, kField, kMagBias, kFull, kBlocks };
constexpr int kBlockDim[kBlocks] = {3, 3, 3, 3, 3, 3, 3, fu::kErrorDim};
const char* const kBlockName[kBlocks] = {"attitude", "position", "velocity", "gyro bias",
                                         "accel bias", "mag field", "mag bias", "full (21)"};

struct MonteCarlo {
  double nees[kEpochs][kBlocks] = {};  // averages over the runs
  // Average NIS of all updates of each kind over all runs and epochs, and their count.
  double nis_gnss_pos = 0, nis_gnss_vel = 0, nis_mag = 0;
  long n_gnss = 0, n_mag = 0;
  // Time-averaged NEES (every GNSS epoch from 1 s to 60 s) of attitude, position, velocity.
  double anees[3] = {};
  long n_anees = 0;
  int rejected_updates = 0;
};

MonteCarlo run_monte_carlo() {
  const Trajectory traj = imunav::sim::test_route(imunav::sim::TestRoute::Combined);
  const fu::Gravity<double> g = test_gravity();
  const std::vector<ImuTruthSample> imu = imunav::sim::exact_imu(traj, kFs, g);
  std::vector<TrajectoryPoint> truth;  // at the IMU stamps
  truth.reserve(imu.size());
  for (const ImuTruthSample& s : imu) truth.push_back(traj.at(s.t));

  const InitialSigma sig0;
  const fu::ErrorCovariance<double> P0 = initial_covariance(sig0);
  const fu::FilterParams<double> params = filter_params();
  const Matrix3d R_pos = kSigmaGnssPos.array().square().matrix().asDiagonal();
  const Matrix3d R_vel = kSigmaGnssVel.array().square().matrix().asDiagonal();
  const Matrix3d R_mag = Matrix3d::Identity() * (kSigmaMag * kSigmaMag);

  std::mt19937_64 rng(kSeed);
  MonteCarlo mc;
  for (int run = 0; run < kRuns; ++run) {
    // Truth of the run's constant quantities.
    const Vector3d b_dtheta = normal3(rng, sig0.b_dtheta), b_dvel = normal3(rng, sig0.b_dvel);
    const Vector3d b_m = normal3(rng, sig0.mag_bias);
    // Filter: truth (+) a draw from P0 for the kinematic states and the field, zero biases.
    const TrajectoryPoint pt0 = traj.at(traj.start_time());
    fu::NominalVector<double> x0 = nominal(pt0, Vector3d::Zero(), Vector3d::Zero(), kField_n, Vector3d::Zero());
    fu::ErrorVector<double> d0 = fu::ErrorVector<double>::Zero();
    fu::err<S::Orientation>(d0) = normal3(rng, sig0.att);
    fu::err<S::Position>(d0) = normal3(rng, sig0.pos);
    fu::err<S::Velocity>(d0) = normal3(rng, sig0.vel);
    fu::err<S::GeomagneticField>(d0) = normal3(rng, sig0.field);
    fu::inject_error(x0, d0);
    fu::ErrorStateFilter<double> filter(params);
    EXPECT_TRUE(filter.set_state(x0));
    EXPECT_TRUE(filter.set_error_covariance(P0));

    int epoch = 0;
    double t_prev = traj.start_time();
    for (size_t k = 0; k < imu.size(); ++k) {
      const ImuTruthSample& s = imu[k];
      const Vector3d w_meas = s.w_b + kFs * b_dtheta + normal3(rng, Vector3d::Constant(kSigmaGyro));
      const Vector3d f_meas = s.f_b + kFs * b_dvel + normal3(rng, Vector3d::Constant(kSigmaAccel));
      EXPECT_TRUE(filter.predict(f_meas, w_meas, s.t - t_prev));
      t_prev = s.t;
      const TrajectoryPoint& tp = truth[k];
      const Matrix3d R_nb = tp.q_nb.toRotationMatrix();
      const int n = static_cast<int>(k) + 1;  // samples so far
      if (n % kMagEvery == 0) {
        const Vector3d z_b = R_nb.transpose() * kField_n + b_m + normal3(rng, Vector3d::Constant(kSigmaMag));
        const auto r = filter.fuse_mag(z_b, R_mag);
        mc.rejected_updates += !r.accepted();
        mc.nis_mag += r.nis;
        ++mc.n_mag;
      }
      if (n % kGnssEvery == 0) {
        // Antenna position and velocity: p + R l, v + R (w_b x l) with the true rate.
        const Vector3d z_p = tp.p_n + R_nb * kLever_b + normal3(rng, kSigmaGnssPos);
        const Vector3d z_v = tp.v_n + R_nb * tp.w_b.cross(kLever_b) + normal3(rng, kSigmaGnssVel);
        const auto rp = filter.fuse_gnss_position(z_p, R_pos, kLever_b);
        const auto rv = filter.fuse_gnss_velocity(z_v, R_vel, kLever_b);
        mc.rejected_updates += !rp.accepted() + !rv.accepted();
        mc.nis_gnss_pos += rp.nis;
        mc.nis_gnss_vel += rv.nis;
        ++mc.n_gnss;

        const fu::ErrorVector<double> dx =
            fu::state_difference<double>(nominal(tp, b_dtheta, b_dvel, kField_n, b_m), filter.state());
        const fu::ErrorCovariance<double>& P = filter.error_covariance();
        const double e[kBlocks] = {block_nees<S::Orientation>(dx, P),
                                   block_nees<S::Position>(dx, P),
                                   block_nees<S::Velocity>(dx, P),
                                   block_nees<S::DeltaAngleBias>(dx, P),
                                   block_nees<S::DeltaVelocityBias>(dx, P),
                                   block_nees<S::GeomagneticField>(dx, P),
                                   block_nees<S::MagnetometerBias>(dx, P),
                                   dx.dot(P.ldlt().solve(dx))};
        for (int b = 0; b < 3; ++b) mc.anees[b] += e[b];
        ++mc.n_anees;
        if (epoch < kEpochs && n == kEpochSeconds[epoch] * kGnssEvery) {
          for (int b = 0; b < kBlocks; ++b) mc.nees[epoch][b] += e[b] / kRuns;
          ++epoch;
        }
      }
    }
  }
  mc.nis_gnss_pos /= static_cast<double>(mc.n_gnss);
  mc.nis_gnss_vel /= static_cast<double>(mc.n_gnss);
  mc.nis_mag /= static_cast<double>(mc.n_mag);
  for (double& a : mc.anees) a /= static_cast<double>(mc.n_anees);
  return mc;
}

// Chi-square quantile for the large degrees of freedom here (150 .. 90000): Wilson-Hilferty,
// k (1 - c + z sqrt(c))^3 with c = 2/(9k), z the normal quantile; relative error < 1e-4
// for k >= 150. (fusion::chi_square_quantile is not used: its closed-form survival series
// under/overflows for k >~ 1400 and it then returns ~1490 whatever k is.)
double chi_square_quantile_large(long k, double p) {
  const double z = fu::normal_quantile<double>(p);
  const double c = 2.0 / (9.0 * static_cast<double>(k));
  const double w = 1.0 - c + z * std::sqrt(c);
  return static_cast<double>(k) * w * w * w;
}

// Two-sided 99 % bounds of the average of `runs` independent chi-square(dof) variables.
std::pair<double, double> bounds(int dof, long runs) {
  const long k = dof * runs;
  return {chi_square_quantile_large(k, 0.005) / static_cast<double>(runs),
          chi_square_quantile_large(k, 0.995) / static_cast<double>(runs)};
}

class Consistency : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static const MonteCarlo result = run_monte_carlo();
    mc_ = &result;
  }
  static const MonteCarlo* mc_;
};
const MonteCarlo* Consistency::mc_ = nullptr;

void check_block(const MonteCarlo& mc, Block b) {
  const auto [lo, hi] = bounds(kBlockDim[b], kRuns);
  for (int i = 0; i < kEpochs; ++i) {
    const double v = mc.nees[i][b];
    std::printf("[ NEES     ] %-10s t = %2d s: %6.3f  (dof %d, 99 %% bounds %.3f .. %.3f)\n", kBlockName[b],
                kEpochSeconds[i], v, kBlockDim[b], lo, hi);
    EXPECT_GT(v, lo) << kBlockName[b] << " at t = " << kEpochSeconds[i] << " s";
    EXPECT_LT(v, hi) << kBlockName[b] << " at t = " << kEpochSeconds[i] << " s";
  }
}

TEST_F(Consistency, AllUpdatesAccepted) { EXPECT_EQ(mc_->rejected_updates, 0); }
TEST_F(Consistency, AttitudeNees) { check_block(*mc_, kAtt); }
TEST_F(Consistency, PositionNees) { check_block(*mc_, kPos); }
TEST_F(Consistency, VelocityNees) { check_block(*mc_, kVel); }
TEST_F(Consistency, FullStateNees) { check_block(*mc_, kFull); }

// The bias and field blocks are reported; they are covered by the full 21-dimensional NEES.
TEST_F(Consistency, ReportOtherBlocks) {
  for (Block b : {kGyroBias, kAccelBias, kField, kMagBias})
    for (int i = 0; i < kEpochs; ++i)
      std::printf("[ NEES     ] %-10s t = %2d s: %6.3f\n", kBlockName[b], kEpochSeconds[i], mc_->nees[i][b]);
}

// Innovation consistency: the NIS averaged over all updates of a kind is chi-square(M n)/n.
TEST_F(Consistency, NisMatchesDimension) {
  const auto [plo, phi] = bounds(3, mc_->n_gnss);
  const auto [mlo, mhi] = bounds(3, mc_->n_mag);
  std::printf("[ NIS      ] gnss pos %.3f, gnss vel %.3f (n %ld, bounds %.3f .. %.3f); mag %.3f (n %ld, bounds "
              "%.3f .. %.3f)\n",
              mc_->nis_gnss_pos, mc_->nis_gnss_vel, mc_->n_gnss, plo, phi, mc_->nis_mag, mc_->n_mag, mlo, mhi);
  EXPECT_GT(mc_->nis_gnss_pos, plo);
  EXPECT_LT(mc_->nis_gnss_pos, phi);
  EXPECT_GT(mc_->nis_gnss_vel, plo);
  EXPECT_LT(mc_->nis_gnss_vel, phi);
  EXPECT_GT(mc_->nis_mag, mlo);
  EXPECT_LT(mc_->nis_mag, mhi);
}

// Time-averaged NEES over all 60 GNSS epochs of all runs. The epochs are correlated in time,
// so there is no exact chi-square bound; a consistent filter gives 3 within a few percent
// (measured 2.88 .. 3.05 over four seeds), the range is +-10 %.
TEST_F(Consistency, TimeAveragedNees) {
  std::printf("[ ANEES    ] attitude %.3f, position %.3f, velocity %.3f (over %ld run-epochs)\n", mc_->anees[0],
              mc_->anees[1], mc_->anees[2], mc_->n_anees);
  for (double a : mc_->anees) {
    EXPECT_GT(a, 2.7);
    EXPECT_LT(a, 3.3);
  }
}

// Findings while setting this test up (1000-run Monte Carlo, seed 3; 1-sigma of a 1000-run
// average: 0.077 for 3 dof, 0.20 for 21 dof):
//  - With these settings the 3-dof blocks average 2.87 .. 3.17 and the full state 21.0 .. 21.7
//    (highest at 15 s); the NIS of GNSS position / velocity / magnetometer are 2.995 / 2.984 /
//    3.001. With an initial attitude sigma of (0.05, 0.05, 0.1) deg the full NEES is
//    20.9 .. 21.1 at every epoch: the filter core is consistent; what remains above is the
//    linearisation effect below.
//  - The bias random walk must be small against the posterior, not the prior: with
//    GyroscopeBiasNoise 1e-12 and AccelerometerBiasNoise 1e-9 the gyro and accel bias NEES
//    fall to 2.2 by 60 s (the filter then rightly believes the constant biases may drift).
//  - Larger initial attitude errors make the EKF optimistic through linearisation about a
//    wrong attitude (gains on m_n / b_m / yaw computed at the wrong point stay locked in):
//    initial sigma (1, 1, 3) deg: full NEES 22.1 of 21 at 15 s, attitude ANEES 3.06;
//    (3, 3, 10) deg: full NEES 29.4 at 5 s, 23.1 at 60 s, attitude 3.3 .. 3.8 throughout.
//    The update's reset G = I - 1/2 [dtheta]x is right: G = I gives 32.9 / attitude 5.3 and
//    G = I + 1/2 [dtheta]x 42.1 / 9.0 at 5 s for the (3, 3, 10) deg case.

}  // namespace
