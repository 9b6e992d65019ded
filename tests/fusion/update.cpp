// The generic update through the filter: the scalar Kalman gain, the gate, the Joseph form with
// tiny noise, error injection and the attitude reset, bad input. Every measurement model's
// update against the dense Joseph form is in the measurement battery (measurements.cpp).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "fusion/test_support.hpp"

namespace imunav::test {
namespace {

ErrorStateFilter<double> filter_with_covariance(double sigma_p) {
  ErrorStateFilter<double> f;
  ErrorCovariance<double> P = ErrorCovariance<double>::Identity() * 1e-4;
  cov<State::Position, State::Position>(P) = Eigen::Matrix3d::Identity() * sigma_p * sigma_p;
  f.set_error_covariance(P);
  return f;
}

TEST(Update, PositionUpdateMatchesScalarKalmanGainAndReturnsResidual) {
  ErrorStateFilter<double> f = filter_with_covariance(2.0);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1.0;
  const auto res = f.fuse_gnss_position(Eigen::Vector3d(5, 0, 0), R, Eigen::Vector3d::Zero());
  ASSERT_TRUE(res.accepted());
  EXPECT_DOUBLE_EQ(res.residual.x(), 5.0);
  EXPECT_NEAR(res.S(0, 0), 5.0, 1e-9);
  EXPECT_NEAR(res.nis, 25.0 / 5.0, 1e-9);
  // K = 4 / 5: the estimate moves 4 m north, the variance becomes 4*1/5.
  EXPECT_NEAR(f.position().x(), 4.0, 1e-9);
  EXPECT_NEAR((cov<State::Position, State::Position>(f.error_covariance()))(0, 0), 0.8, 1e-9);
}

TEST(Update, GateRejectsOutlierAndLeavesStateUntouched) {
  ErrorStateFilter<double> f = filter_with_covariance(1.0);
  const auto x0 = f.state();
  const auto P0 = f.error_covariance();
  const double gate = chi_square_quantile<double>(3, 0.9999);
  const auto res = f.fuse_gnss_position(Eigen::Vector3d(50, 0, 0), Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), gate);
  EXPECT_EQ(res.status, UpdateStatus::Gated);
  EXPECT_GT(res.nis, gate);
  EXPECT_EQ(f.state(), x0);
  EXPECT_EQ(f.error_covariance(), P0);
  const auto ok = f.fuse_gnss_position(Eigen::Vector3d(1, 0, 0), Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), gate);
  EXPECT_TRUE(ok.accepted());
}

TEST(Update, JosephFormStaysSymmetricPositiveDefiniteForTinyNoise) {
  std::mt19937_64 rng(5);
  ErrorStateFilter<double> f;
  f.set_state(random_state(rng));
  Eigen::Matrix<double, kErrorDim, kErrorDim> A = Eigen::Matrix<double, kErrorDim, kErrorDim>::Random();
  f.set_error_covariance(A * A.transpose() * 10.0 + ErrorCovariance<double>::Identity() * 1e-6);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d z = f.position() + Eigen::Vector3d::Random() * 1e-3;
    ASSERT_TRUE(f.fuse_gnss_position(z, Eigen::Matrix3d::Identity() * 1e-12, Eigen::Vector3d(0.1, 0, 0)).accepted());
    ASSERT_TRUE(f.fuse_mag(f.state().segment<3>(16) * 0 + Eigen::Vector3d(20, 1, 44), Eigen::Matrix3d::Identity() * 1e-10).status !=
                UpdateStatus::NumericalFailure);
  }
  const ErrorCovariance<double>& P = f.error_covariance();
  EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
  Eigen::SelfAdjointEigenSolver<ErrorCovariance<double>> es(P);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-12);
  EXPECT_TRUE(f.state().allFinite());
  EXPECT_NEAR(f.orientation().norm(), 1.0, 1e-12);
}

TEST(Update, ErrorInjectionAndResetOfTheAttitude) {
  // An update that observes a quaternion part moves the attitude on the manifold.
  ErrorStateFilter<double> f;
  ErrorCovariance<double> P = ErrorCovariance<double>::Identity() * 1e-2;
  f.set_error_covariance(P);
  const double target_qz = std::sin(0.05);  // yaw of 0.1 rad
  const auto res = f.correct<1>({3}, Eigen::Matrix<double, 1, 1>(target_qz), Eigen::Matrix<double, 1, 1>(1e-12));
  ASSERT_TRUE(res.accepted());
  EXPECT_NEAR(f.orientation().z(), target_qz, 1e-4);
  EXPECT_NEAR(f.orientation().norm(), 1.0, 1e-12);
  const double var_yaw = cov<State::Orientation, State::Orientation>(f.error_covariance())(2, 2);
  EXPECT_LT(var_yaw, 1e-6);
}

TEST(Update, RefusesBadInputWithoutChangingTheState) {
  ErrorStateFilter<double> f;
  const auto x0 = f.state();
  EXPECT_FALSE(f.predict(Eigen::Vector3d(0, 0, -9.8), Eigen::Vector3d::Zero(), 0.0));
  EXPECT_FALSE(f.predict(Eigen::Vector3d(NAN, 0, -9.8), Eigen::Vector3d::Zero(), 0.01));
  EXPECT_EQ(f.correct<1>({22}, Eigen::Matrix<double, 1, 1>(1), Eigen::Matrix<double, 1, 1>(1)).status,
            UpdateStatus::NumericalFailure);
  EXPECT_EQ(f.fuse_gnss_position(Eigen::Vector3d(NAN, 0, 0), Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()).status,
            UpdateStatus::NumericalFailure);
  EXPECT_EQ(f.state(), x0);
}

}  // namespace
}  // namespace imunav::test
