// The optional scale-factor layout (state.hpp ScaleFactors, scale_factor_propagation.hpp): its
// block table, its transition against numerical differences through the manifold, its
// structured covariance step against the dense one, and a filter that carries the states
// without uncertainty against the 22-state filter.
#include <gtest/gtest.h>

#include "fusion/test_support.hpp"
#include "imunav/fusion/rts.hpp"

namespace imunav::test {
namespace {

using SF = ScaleFactors;
using X28 = NominalVectorOf<double, SF>;
using P27 = ErrorCovarianceOf<double, SF>;
constexpr int kN = SF::error_dim;

X28 random_scaled_state(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  X28 x;
  x.head<kNominalDim>() = random_state(rng);
  for (int i = kNominalDim; i < SF::nominal_dim; ++i) x(i) = 0.02 * n(rng);
  return x;
}

TEST(ScaleFactorLayout, ExtendsTheTwentyTwoStatesWithoutMovingThem) {
  for (std::size_t b = 0; b < State::kTable.size(); ++b) {
    EXPECT_EQ(State::kScaleFactorTable[b].idx, State::kTable[b].idx);
    EXPECT_EQ(State::kScaleFactorTable[b].err_idx, State::kTable[b].err_idx);
  }
  int idx = 0, err_idx = 0;
  for (const StateBlockInfo& b : State::kScaleFactorTable) {
    EXPECT_EQ(b.idx, idx) << b.name;
    EXPECT_EQ(b.err_idx, err_idx) << b.name;
    idx += b.dim;
    err_idx += b.err_dim;
  }
  EXPECT_EQ(idx, SF::nominal_dim);
  EXPECT_EQ(err_idx, SF::error_dim);
}

// F = d x' (-) / d x (+) of one step of the 28-element state, scale columns included.
TEST(ScaleFactorPropagation, JacobianMatchesManifoldDifference) {
  for (int seed = 0; seed < 6; ++seed) {
    std::mt19937_64 rng(77 + seed);
    const X28 x0 = random_scaled_state(rng);
    const Eigen::Vector3d f_b(1.5, -0.7, -9.3), w_b(0.8, -0.5, 1.9);
    const double fs = 100, dt = 0.013;
    Gravity<double> g;
    g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6) * 1e4;
    X28 x1 = x0;
    Transition<double> F;
    const ScaleTransition<double> S = propagate_nominal_scaled(x1, f_b, w_b, dt, fs, g, F);
    const P27 analytic = transition_matrix_scaled(F, S);
    P27 numeric;
    const double eps = 1e-6;
    for (int i = 0; i < kN; ++i) {
      X28 xp = x0, xm = x0;
      ErrorVectorOf<double, SF> d = ErrorVectorOf<double, SF>::Zero();
      d(i) = eps;
      inject_error(xp, d);
      inject_error(xm, -d);
      Transition<double> Fp, Fm;
      propagate_nominal_scaled(xp, f_b, w_b, dt, fs, g, Fp);
      propagate_nominal_scaled(xm, f_b, w_b, dt, fs, g, Fm);
      numeric.col(i) = (state_difference(xp, x1) - state_difference(xm, x1)) / (2 * eps);
    }
    const double err = (analytic - numeric).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 1e-7 * std::max(1.0, numeric.cwiseAbs().maxCoeff())) << "seed " << seed << "\n"
                                                                        << (analytic - numeric);
    // The scale columns are not zero (the test would pass on a transition without them).
    EXPECT_GT((numeric.block<9, 6>(0, kErrorDim).cwiseAbs().maxCoeff()), 1e-3);
  }
}

// The smoother's interval transition with the scale states (fusion/rts.hpp): the composed rows
// theta, p, v over columns 0..14 and the six scale columns are those of the dense product of the
// 27 x 27 sub-step transitions, whose other entries stay the identity's.
TEST(ScaleFactorSmoother, ComposedIntervalTransitionEqualsTheDenseProduct) {
  std::mt19937_64 rng(78);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  X28 x = random_scaled_state(rng);
  Gravity<double> g;
  g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6) * 1e4;
  NavTransitionOf<double, SF> G = nav_transition_identity<double, SF>();
  P27 dense = P27::Identity();
  for (int k = 0; k < 7; ++k) {
    const Eigen::Vector3d f_b(3 * u(rng), 3 * u(rng), -9.8 + 3 * u(rng)), w_b(2 * u(rng), 2 * u(rng), 2 * u(rng));
    Transition<double> F;
    const ScaleTransition<double> S = propagate_nominal_scaled(x, f_b, w_b, 0.01 + 0.005 * u(rng), 100.0, g, F);
    compose_transition(G, F, S);
    dense = transition_matrix_scaled(F, S) * dense;
  }
  P27 from_blocks = P27::Identity();
  from_blocks.topLeftCorner<9, 15>() = G.leftCols<15>();
  from_blocks.block<9, 6>(0, kErrorDim) = G.rightCols<6>();
  EXPECT_LT((from_blocks - dense).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, dense.cwiseAbs().maxCoeff()))
      << "composed\n" << from_blocks << "\ndense\n" << dense;
  EXPECT_GT((dense.block<9, 6>(0, kErrorDim).cwiseAbs().maxCoeff()), 1e-3);  // the scale columns are there
}

// One backward step with the scale states against the textbook formulas with the dense
// transition: C = P_a|a Phi^T P_b|a^-1, x^s_a = x_a|a (+) C (x^s_b (-) x_b|a),
// P^s_a = P_a|a + C (P^s_b - P_b|a) C^T.
TEST(ScaleFactorSmoother, BackwardStepEqualsTheDenseFormulas) {
  std::mt19937_64 rng(79);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto random_cov = [&] {
    const Eigen::Matrix<double, kN, kN> A = Eigen::Matrix<double, kN, kN>::NullaryExpr([&] { return u(rng); });
    P27 P = 1e-2 * A * A.transpose() + 1e-3 * P27::Identity();
    return P27(0.5 * (P + P.transpose()));
  };
  RtsNode<double, SF> a, b;
  a.x_post = random_scaled_state(rng);
  a.P_post = random_cov();
  X28 x = a.x_post;
  Gravity<double> g;
  P27 Phi = P27::Identity();
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector3d f_b(3 * u(rng), 3 * u(rng), -9.8 + 3 * u(rng)), w_b(2 * u(rng), 2 * u(rng), 2 * u(rng));
    Transition<double> F;
    const ScaleTransition<double> S = propagate_nominal_scaled(x, f_b, w_b, 0.01, 100.0, g, F);
    compose_transition(b.G, F, S);
    Phi = transition_matrix_scaled(F, S) * Phi;
  }
  b.x_pred = x;
  b.P_pred = P27(Phi * a.P_post * Phi.transpose() + 1e-3 * P27::Identity());
  ErrorVectorOf<double, SF> d;
  for (int i = 0; i < kN; ++i) d(i) = 0.01 * u(rng);
  X28 xs = b.x_pred;
  inject_error(xs, d);
  P27 Ps = random_cov();
  const P27 Ps_b = Ps;
  const X28 xs_b = xs;
  rts_step<double, SF>(a, b, xs, Ps);
  const P27 C = a.P_post * Phi.transpose() * b.P_pred.inverse();
  X28 x_expected = a.x_post;
  inject_error(x_expected, ErrorVectorOf<double, SF>(C * state_difference(xs_b, b.x_pred)));
  const P27 P_expected = a.P_post + C * (Ps_b - b.P_pred) * C.transpose();
  EXPECT_LT((xs - x_expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((Ps - P_expected).cwiseAbs().maxCoeff(), 1e-9 * P_expected.cwiseAbs().maxCoeff());
}

TEST(ScaleFactorPropagation, StructuredEqualsDenseReference) {
  std::mt19937_64 rng(11);
  X28 x = random_scaled_state(rng);
  const Eigen::Matrix<double, kN, kN> A = Eigen::Matrix<double, kN, kN>::Random();
  P27 P = A * A.transpose() + P27::Identity();
  P = (0.5 * (P + P.transpose())).eval();
  P27 P_dense = P;
  ProcessNoise<double> noise;
  noise.accelerometer_noise = Eigen::Vector3d(1e-3, 2e-3, 3e-3);
  ScaleFactorNoise<double> sn;
  sn.gyroscope_scale_noise = Eigen::Vector3d(1e-8, 2e-8, 3e-8);
  sn.accelerometer_scale_noise = Eigen::Vector3d(4e-8, 5e-8, 6e-8);
  Gravity<double> g;
  g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d f_b = Eigen::Vector3d::Random() * 5 + Eigen::Vector3d(0, 0, -9.8);
    const Eigen::Vector3d w_b = Eigen::Vector3d::Random() * 2;
    Transition<double> F;
    const ScaleTransition<double> S =
        propagate_nominal_scaled(x, f_b, w_b, 0.0025 * (1 + 0.3 * (k % 3)), 400.0, g, F);
    propagate_covariance_scaled(P, F, S, noise, sn, 400.0);
    propagate_covariance_scaled_dense(P_dense, F, S, noise, sn, 400.0);
  }
  EXPECT_LT((P - P_dense).cwiseAbs().maxCoeff(), 1e-10 * P_dense.cwiseAbs().maxCoeff());
  EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

// With the scale states known exactly (zero variance, no random walk) the 27-state filter is the
// 22-state one: the same states and covariance through predicts and every kind of update.
TEST(ScaleFactorFilter, WithExactlyKnownScalesIsTheTwentyTwoStateFilter) {
  std::mt19937_64 rng(5);
  const NominalVector<double> x0 = random_state(rng, true);
  FilterParams<double> params;
  params.imu_sample_rate_hz = 100;
  params.noise.gyroscope_noise.setConstant(1e-6);
  params.noise.accelerometer_noise.setConstant(1e-3);
  params.scale_noise.gyroscope_scale_noise.setZero();
  params.scale_noise.accelerometer_scale_noise.setZero();
  ErrorStateFilter<double> f22(params);
  ErrorStateFilter<double, SF> f27(params);
  X28 x28 = X28::Zero();
  x28.head<kNominalDim>() = x0;
  ASSERT_TRUE(f22.set_state(x0));
  ASSERT_TRUE(f27.set_state(x28));
  ErrorVector<double> sd;
  sd << 0.01, 0.01, 0.05, 2, 2, 3, 0.3, 0.3, 0.3, Eigen::Vector3d::Constant(1e-5), Eigen::Vector3d::Constant(1e-3),
      Eigen::Vector3d::Constant(1.0), Eigen::Vector3d::Constant(3.0);
  const ErrorCovariance<double> P0 = sd.array().square().matrix().asDiagonal();
  P27 P0_27 = P27::Zero();
  P0_27.topLeftCorner<kErrorDim, kErrorDim>() = P0;
  ASSERT_TRUE(f22.set_error_covariance(P0));
  ASSERT_TRUE(f27.set_error_covariance(P0_27));
  const Eigen::Vector3d l_b(0.2, 0.1, -0.4);
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d f_b = Eigen::Vector3d::Random() + Eigen::Vector3d(0, 0, -9.8);
    const Eigen::Vector3d w_b = Eigen::Vector3d::Random() * 0.5;
    ASSERT_TRUE(f22.predict(f_b, w_b));
    ASSERT_TRUE(f27.predict(f_b, w_b));
    if (k % 10 == 9) {
      const Eigen::Vector3d z = Eigen::Vector3d(20, 2, 45) + Eigen::Vector3d::Random();
      EXPECT_EQ(f22.fuse_mag(z, Eigen::Matrix3d::Identity()).accepted(),
                f27.fuse_mag(z, Eigen::Matrix3d::Identity()).accepted());
    }
    if (k % 100 == 99) {
      const Eigen::Vector3d zp = x0.segment<3>(State::Position::idx) + 3 * Eigen::Vector3d::Random();
      const Eigen::Vector3d zv = 0.5 * Eigen::Vector3d::Random();
      f22.fuse_gnss_position(zp, Eigen::Matrix3d::Identity() * 4, l_b);
      f27.fuse_gnss_position(zp, Eigen::Matrix3d::Identity() * 4, l_b);
      f22.fuse_gnss_velocity(zv, Eigen::Matrix3d::Identity() * 0.01, l_b);
      f27.fuse_gnss_velocity(zv, Eigen::Matrix3d::Identity() * 0.01, l_b);
      f22.fuse_zero_angular_rate(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-8);
      f27.fuse_zero_angular_rate(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-8);
    }
  }
  const NominalVector<double> a = f22.state();
  const NominalVector<double> b = f27.state().head<kNominalDim>();
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, a.cwiseAbs().maxCoeff()));
  const ErrorCovariance<double> Pa = f22.error_covariance();
  const ErrorCovariance<double> Pb = f27.error_covariance().topLeftCorner<kErrorDim, kErrorDim>();
  EXPECT_LT((Pa - Pb).cwiseAbs().maxCoeff(), 1e-9 * Pa.cwiseAbs().maxCoeff());
  EXPECT_EQ(f27.error_covariance().bottomRows<6>().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(f27.gyro_scale().norm() + f27.accel_scale().norm(), 0.0);
}

// A known gyro scale error enters the strapdown step as the model says: with k_g set to the
// sensor's error, a rotation measured 2 % large integrates to the true angle.
TEST(ScaleFactorFilter, TheScaleStateCorrectsTheMeasuredRate) {
  FilterParams<double> params;
  params.imu_sample_rate_hz = 100;
  ErrorStateFilter<double, SF> f(params);
  X28 x = f.state();
  x.segment<3>(State::GyroscopeScale::idx) = Eigen::Vector3d(0, 0, 0.02);
  ASSERT_TRUE(f.set_state(x));
  const double w_true = 0.5;  // rad/s about z for 2 s
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(f.predict(Eigen::Vector3d(0, 0, -9.8), Eigen::Vector3d(0, 0, w_true * 1.02)));
  const double yaw = 2 * std::atan2(f.orientation().z(), f.orientation().w());
  // First order in k: (1 - k)(1 + k) = 1 - k^2, 4e-4 of the 1 rad turned.
  EXPECT_NEAR(yaw, 1.0, 5e-4);
  EXPECT_GT(std::abs(yaw - 1.02), 0.015);
}

}  // namespace
}  // namespace imunav::test
