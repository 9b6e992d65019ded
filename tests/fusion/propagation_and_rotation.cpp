// The propagation (its Jacobian against numerical differences through the manifold: perturb
// with boxplus, compare with boxminus; the nominal step against the textbook strapdown; the
// structured covariance propagation against the dense one) and the rotation helpers of
// rotation.hpp, at the identity attitude and at large random attitudes. The measurement models'
// Jacobians are checked by the battery of measurement_battery.hpp (measurements.cpp).
#include <gtest/gtest.h>

#include "fusion/test_support.hpp"
#include "imunav/fusion/rts.hpp"

namespace imunav::test {
namespace {

class PropagationStep : public ::testing::TestWithParam<int> {
 protected:
  // Seed 0 is the identity attitude; the others are random attitudes.
  NominalVector<double> state() {
    std::mt19937_64 rng(1234 + GetParam());
    return random_state(rng, GetParam() == 0);
  }
};

template <int M>
void expect_close(const Eigen::Matrix<double, M, kErrorDim>& analytic,
                  const Eigen::Matrix<double, M, kErrorDim>& numeric, double tol) {
  const double scale = std::max(1.0, numeric.cwiseAbs().maxCoeff());
  EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), tol * scale) << "analytic\n"
                                                                      << analytic << "\nnumeric\n"
                                                                      << numeric;
}

// F = d x' (-) / d x (+) of one propagation step, for a large rate and a jittered interval.
TEST_P(PropagationStep, JacobianMatchesManifoldDifference) {
  const NominalVector<double> x0 = state();
  const Eigen::Vector3d f_b(1.5, -0.7, -9.3), w_b(0.8, -0.5, 1.9);
  const double fs = 100, dt = 0.013;  // 1.3 nominal intervals: exercises the dt scaling
  Gravity<double> g;
  g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6) * 1e4;  // exaggerated to be visible
  NominalVector<double> x1 = x0;
  const Transition<double> F = propagate_nominal(x1, f_b, w_b, dt, fs, g);
  const ErrorCovariance<double> analytic = transition_matrix(F);
  const auto numeric = numeric_jacobian<kErrorDim>(x0, [&](const NominalVector<double>& xx) {
    NominalVector<double> y = xx;
    propagate_nominal(y, f_b, w_b, dt, fs, g);
    return state_difference(y, x1);
  });
  expect_close<kErrorDim>(analytic, numeric, 1e-7);
}

// The nominal step (written out by components for speed) against the model in propagation.hpp's
// header written with Eigen's products: q' = q (x) Exp(dtheta), v' = v + R_nb u + g(p) dt,
// p' = p + (v + v') dt / 2, biases and field unchanged.
TEST_P(PropagationStep, NominalStepEqualsTheTextbookStrapdown) {
  const NominalVector<double> x0 = state();
  std::mt19937_64 rng(100 + GetParam());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d f_b(3 * u(rng), 3 * u(rng), -9.8 + 3 * u(rng)), w_b(2 * u(rng), 2 * u(rng), 2 * u(rng));
  const double fs = 100, dt = 0.013;
  Gravity<double> g;
  g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6) * 1e4;
  NominalVector<double> x1 = x0;
  propagate_nominal(x1, f_b, w_b, dt, fs, g);

  const double s = dt * fs;
  const Eigen::Vector3d dtheta = w_b * dt - s * seg<State::DeltaAngleBias>(x0);
  const Eigen::Vector3d dvel = f_b * dt - s * seg<State::DeltaVelocityBias>(x0);
  const Eigen::Quaterniond q = quat_from_vec<double>(seg<State::Orientation>(x0));
  const Eigen::Vector3d uu = dvel + 0.5 * dtheta.cross(dvel);
  const Eigen::Vector3d p = seg<State::Position>(x0), v = seg<State::Velocity>(x0);
  const Eigen::Vector3d v1 = v + q.toRotationMatrix() * uu + g.at(p) * dt;
  NominalVector<double> expected = x0;
  seg<State::Orientation>(expected) = vec_from_quat<double>((q * quat_exp<double>(dtheta)).normalized());
  seg<State::Velocity>(expected) = v1;
  seg<State::Position>(expected) = p + 0.5 * dt * (v + v1);
  EXPECT_LT((x1 - expected).cwiseAbs().maxCoeff(), 1e-13) << (x1 - expected).transpose();
}

INSTANTIATE_TEST_SUITE_P(IdentityAndRandomAttitudes, PropagationStep, ::testing::Range(0, 8));

// The smoother's solve with the predicted covariance (fusion/rts.hpp, cholesky_solve_rows)
// against Eigen's: X = P^-1 B for a random, badly conditioned covariance.
TEST(Propagation, SmootherCholeskySolveEqualsEigens) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  ErrorCovariance<double> A, B;
  for (int i = 0; i < kErrorDim; ++i)
    for (int j = 0; j < kErrorDim; ++j) A(i, j) = n(rng), B(i, j) = n(rng);
  ErrorCovariance<double> P = A * A.transpose();
  for (int i = 0; i < kErrorDim; ++i) P(i, i) += std::pow(10.0, -8.0 + 0.5 * i);  // 1e-8 .. 1e2 scales
  const Eigen::LLT<ErrorCovariance<double>> llt(P);
  ASSERT_EQ(llt.info(), Eigen::Success);
  Eigen::Matrix<double, kErrorDim, kErrorDim, Eigen::RowMajor> X = B;
  cholesky_solve_rows(llt.matrixLLT(), X);
  const ErrorCovariance<double> expected = llt.solve(B);
  EXPECT_LT((ErrorCovariance<double>(X) - expected).norm(), 1e-9 * expected.norm());
  EXPECT_LT((P * ErrorCovariance<double>(X) - B).norm(), 1e-9 * B.norm());
}

// The smoother's interval transition (fusion/rts.hpp): composing sub-steps block by block gives
// rows 0..8, columns 0..14 of the dense product F_n ... F_1, and the product's other entries are
// those of the identity (the structure NavTransition relies on).
TEST(Propagation, ComposedIntervalTransitionEqualsTheDenseProduct) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  NominalVector<double> x = random_state(rng, false);
  Gravity<double> g;
  g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6) * 1e4;
  NavTransition<double> G = nav_transition_identity<double>();
  ErrorCovariance<double> dense = ErrorCovariance<double>::Identity();
  for (int k = 0; k < 7; ++k) {
    const Eigen::Vector3d f_b(3 * u(rng), 3 * u(rng), -9.8 + 3 * u(rng)), w_b(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const Transition<double> F = propagate_nominal(x, f_b, w_b, 0.01 + 0.005 * u(rng), 100.0, g);
    compose_transition(G, F);
    dense = transition_matrix(F) * dense;
  }
  ErrorCovariance<double> from_blocks = ErrorCovariance<double>::Identity();
  from_blocks.topLeftCorner<9, 15>() = G;
  EXPECT_LT((from_blocks - dense).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, dense.cwiseAbs().maxCoeff()))
      << "composed\n" << from_blocks << "\ndense\n" << dense;
}

TEST(Propagation, StructuredEqualsDenseReference) {
  std::mt19937_64 rng(7);
  NominalVector<double> x = random_state(rng);
  // A random symmetric positive definite covariance with correlations everywhere.
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  ErrorCovariance<double> P = A * A.transpose() + ErrorCovariance<double>::Identity();
  // A A^T is not bit-symmetric where the product is vectorised with fused multiply-adds; the
  // filter keeps P exactly symmetric, so the test starts from an exactly symmetric P too.
  P = (0.5 * (P + P.transpose())).eval();
  ErrorCovariance<double> P_dense = P;
  ProcessNoise<double> noise;
  noise.accelerometer_noise = Eigen::Vector3d(1e-3, 2e-3, 3e-3);
  Gravity<double> g;
  g.gradient = Eigen::Vector3d(-1.5e-6, -1.6e-6, 3.1e-6);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d f_b = Eigen::Vector3d::Random() * 5 + Eigen::Vector3d(0, 0, -9.8);
    const Eigen::Vector3d w_b = Eigen::Vector3d::Random() * 2;
    const Transition<double> F = propagate_nominal(x, f_b, w_b, 0.0025 * (1 + 0.3 * (k % 3)), 400.0, g);
    propagate_covariance(P, F, noise, 400.0);
    propagate_covariance_dense(P_dense, F, noise, 400.0);
  }
  EXPECT_LT((P - P_dense).cwiseAbs().maxCoeff(), 1e-10 * P_dense.cwiseAbs().maxCoeff());
  EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Rotation, ExpLogRoundTripAndBoxOperators) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 100; ++i) {
    Eigen::Vector3d v(u(rng), u(rng), u(rng));
    if (v.norm() > 3.1) v *= 3.1 / v.norm();
    EXPECT_LT((quat_log(quat_exp(v)) - v).norm(), 1e-12);
    const Eigen::Quaterniond q = quat_exp(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const Eigen::Vector3d d(u(rng) * 0.1, u(rng) * 0.1, u(rng) * 0.1);
    EXPECT_LT((boxminus(boxplus(q, d), q) - d).norm(), 1e-12);
  }
  EXPECT_LT((quat_log(quat_exp(Eigen::Vector3d(1e-9, -2e-9, 3e-10))) - Eigen::Vector3d(1e-9, -2e-9, 3e-10)).norm(), 1e-20);
}

TEST(Rotation, RightJacobian) {
  const Eigen::Vector3d v(0.7, -1.2, 0.4), dv(1e-6, -2e-6, 1.5e-6);
  const Eigen::Vector3d lhs = boxminus(quat_exp<double>(v + dv), quat_exp<double>(v));
  EXPECT_LT((lhs - right_jacobian<double>(v) * dv).norm(), 1e-11);
}

// The closed forms the strapdown step uses: right_jacobian's outer-product form and scale
// against I - c1 [v]x + c2 [v]x^2 (both branches: series and sin/cos), mul_skew against R [a]x.
TEST(Rotation, ClosedFormsEqualTheTextbookProducts) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const double mag = i % 2 ? 1e-3 : 2.0;  // under and over so3_series_limit
    const Eigen::Vector3d v = mag * Eigen::Vector3d(u(rng), u(rng), u(rng)), a(u(rng), u(rng), u(rng));
    const double th = v.norm(), s = 3 * u(rng);
    const Eigen::Matrix3d V = skew(v);
    const Eigen::Matrix3d Jr = Eigen::Matrix3d::Identity() - (1 - std::cos(th)) / (th * th) * V +
                               (th - std::sin(th)) / (th * th * th) * V * V;
    // The textbook form itself cancels for small angles (1 - cos a): compare at its accuracy.
    EXPECT_LT((right_jacobian<double>(v, s) - s * Jr).cwiseAbs().maxCoeff(), 1e-9 * (1 + std::abs(s)));
    const Eigen::Matrix3d R = quat_exp<double>(Eigen::Vector3d(u(rng), u(rng), u(rng))).toRotationMatrix();
    EXPECT_LT((mul_skew<double>(R, a) - R * skew(a)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((mul_skew<double>(R, s, a) - R * (s * Eigen::Matrix3d::Identity() + skew(a))).cwiseAbs().maxCoeff(), 1e-14);
  }
}

// The attitude normalisation of the nominal step (near_unit_inverse_norm): over a long chain of
// steps the attitude stays unit to rounding (double and float); a quaternion far from unit (the
// exact branch) comes out unit as well, its direction kept.
template <typename T>
void check_near_unit_normalisation(T tol) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  NominalVector<T> x = NominalVector<T>::Zero();
  x(State::Orientation::idx) = T(1);
  Gravity<T> g;
  g.g0_n.setZero();
  const T fs = T(100), dt = T(0.01);
  for (int i = 0; i < 100000; ++i) {  // rotation increments of up to 0.02 rad, as in predict()
    const Eigen::Matrix<T, 3, 1> w(T(u(rng)), T(u(rng)), T(u(rng)));
    propagate_nominal(x, Eigen::Matrix<T, 3, 1>::Zero().eval(), w, dt, fs, g);
  }
  EXPECT_LT(std::abs(seg<State::Orientation>(x).norm() - T(1)), tol);
  for (const double scale : {1.0 + 1e-3, 0.5, 3.0}) {
    const Eigen::Quaternion<T> r(T(scale * 0.5), T(scale * 0.5), T(scale * -0.5), T(scale * 0.5));
    const Eigen::Matrix<T, 4, 1> n = near_unit_inverse_norm(r.squaredNorm()) * r.coeffs();
    EXPECT_LT(std::abs(n.norm() - T(1)), tol) << scale;
    EXPECT_LT((n - r.coeffs().normalized()).norm(), tol) << scale;
  }
}
TEST(Rotation, NearUnitNormalisation) {
  check_near_unit_normalisation<double>(4e-16);
  check_near_unit_normalisation<float>(2.5e-7f);
}

TEST(Rotation, EulerRoundTripAndErrorJacobian) {
  const double r = 0.3, p = -0.4, y = 2.5;
  const Eigen::Quaterniond q = quat_from_euler(r, p, y);
  EXPECT_LT((euler_from_quat(q) - Eigen::Vector3d(r, p, y)).norm(), 1e-12);
  // d euler / d dtheta_b numerically.
  const Eigen::Matrix3d W = euler_error_jacobian(r, p);
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d(i) = 1e-6;
    const Eigen::Vector3d num = (euler_from_quat(boxplus(q, d)) - euler_from_quat(boxplus(q, (-d).eval()))) / 2e-6;
    EXPECT_LT((num - W.col(i)).norm(), 1e-8);
  }
}

TEST(Rotation, QuaternionErrorJacobianInverse) {
  const Eigen::Quaterniond q = quat_from_euler(0.3, -1.0, 2.0);
  EXPECT_LT((quat_error_jacobian_inverse(q) * quat_error_jacobian(q) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

}  // namespace
}  // namespace imunav::test
