// Filter integrity under a million steps of random but valid-range inputs: rates and specific
// forces up to consumer sensor ranges, jittered intervals and gaps, updates in random order
// with random noise levels and occasional outliers. The state never becomes NaN or infinite,
// the quaternion stays unit, the covariance stays symmetric and positive semi-definite, in
// double and in float.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "imunav/fusion/filter.hpp"

namespace {

using namespace imunav::fusion;

template <typename T>
void run_random_steps(std::uint64_t seed, int steps, double max_nonpsd_rel) {
  using V = Vec3<T>;
  using M = Mat3<T>;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto vec = [&](double s) { return V(T(s * u(rng)), T(s * u(rng)), T(s * u(rng))); };

  FilterParams<T> p;
  p.imu_sample_rate_hz = T(400);
  p.noise.gyroscope_noise = V::Constant(T(1e-5));
  p.noise.accelerometer_noise = V::Constant(T(1e-2));
  p.noise.gyroscope_bias_noise = V::Constant(T(1e-12));
  p.noise.accelerometer_bias_noise = V::Constant(T(1e-9));
  p.noise.geomagnetic_vector_noise = V::Constant(T(1e-6));
  p.noise.magnetometer_bias_noise = V::Constant(T(1e-7));
  p.gravity.g0_n = V(T(0), T(0), T(9.81));
  p.gravity.gradient = V(T(-1.5e-6), T(-1.5e-6), T(3.1e-6));
  ErrorStateFilter<T> f(p);
  NominalVector<T> x = f.state();
  seg<State::GeomagneticField>(x) = V(T(20), T(2), T(44));
  f.set_state(x);
  ErrorCovariance<T> P0 = ErrorCovariance<T>::Identity() * T(1e-2);
  f.set_error_covariance(P0);

  const T gate = chi_square_quantile<T>(3, T(0.9999));
  int accepted = 0, gated = 0;
  for (int k = 0; k < steps; ++k) {
    // Up to +-8 rad/s and +-40 m/s^2 (about 4 g) in any direction.
    const V w_b = vec(8.0);
    const V f_b = vec(40.0);
    double dt = 0.0025 * (1.0 + 0.3 * u(rng));
    if (u01(rng) < 1e-4) dt = 0.2 + 0.8 * u01(rng);  // a gap of up to 1 s
    ASSERT_TRUE(f.predict(f_b, w_b, T(dt)));
    const double r = u01(rng);
    UpdateResult<T, 3> res;
    bool updated = false;
    if (r < 0.01) {  // GNSS position near the estimate, random accuracy, 2 % outliers of up to 200 m
      const T s = T(0.01 + 10.0 * u01(rng));
      V z = f.position() + vec(s);
      if (u01(rng) < 0.02) z += vec(200.0);
      res = f.fuse_gnss_position(z, M::Identity() * s * s, V(T(0.1), T(0), T(-0.2)), gate);
      updated = true;
    } else if (r < 0.02) {
      const T s = T(0.01 + u01(rng));
      res = f.fuse_gnss_velocity(f.velocity() + vec(s), M::Identity() * s * s, V(T(0.1), T(0), T(-0.2)), gate);
      updated = true;
    } else if (r < 0.06) {
      const V m_b = f.orientation().conjugate() * V(T(20), T(2), T(44)) + vec(1.0);
      res = f.fuse_mag(m_b, M::Identity() * T(0.25), gate);
      updated = true;
    } else if (r < 0.061) {
      res = UpdateResult<T, 3>();
      const auto c = f.template correct<1>({9}, Eigen::Matrix<T, 1, 1>(f.velocity().z()), Eigen::Matrix<T, 1, 1>(T(0.01)));
      accepted += c.accepted() ? 1 : 0;
    }
    if (updated) {
      accepted += res.accepted() ? 1 : 0;
      gated += res.status == UpdateStatus::Gated ? 1 : 0;
    }
    if (k % 5000 == 0 || k == steps - 1) {
      const NominalVector<T>& xs = f.state();
      ASSERT_TRUE(xs.allFinite()) << "step " << k;
      ASSERT_NEAR(double(f.orientation().norm()), 1.0, 1e-5) << "step " << k;
      const ErrorCovariance<T>& P = f.error_covariance();
      ASSERT_TRUE(P.allFinite()) << "step " << k;
      ASSERT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), T(0)) << "step " << k;
      const Eigen::Matrix<double, kErrorDim, kErrorDim> Pd = P.template cast<double>();
      const double min_eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kErrorDim, kErrorDim>>(Pd).eigenvalues().minCoeff();
      ASSERT_GE(min_eig, -max_nonpsd_rel * Pd.diagonal().maxCoeff()) << "step " << k;
    }
  }
  EXPECT_GT(accepted, steps / 100);
  EXPECT_GT(gated, 0);
}

TEST(FilterIntegrity, MillionRandomStepsInDouble) { run_random_steps<double>(1, 1'000'000, 1e-12); }
TEST(FilterIntegrity, MillionRandomStepsInFloat) { run_random_steps<float>(2, 1'000'000, 1e-5); }

}  // namespace
