// Test helpers for the filter core: random states and numerical Jacobians through the manifold.
#pragma once

#include <random>

#include "imunav/fusion/filter.hpp"

namespace imunav::test {

using namespace imunav::fusion;

// A nominal state with a uniformly random attitude and random other blocks of realistic size.
inline NominalVector<double> random_state(std::mt19937_64& rng, bool identity_attitude = false) {
  std::normal_distribution<double> n(0.0, 1.0);
  NominalVector<double> x;
  for (int i = 0; i < kNominalDim; ++i) x(i) = n(rng);
  Eigen::Vector4d q(n(rng), n(rng), n(rng), n(rng));
  if (identity_attitude) q = Eigen::Vector4d(1, 0, 0, 0);
  seg<State::Orientation>(x) = q.normalized();
  seg<State::Position>(x) *= 100.0;
  seg<State::Velocity>(x) *= 5.0;
  seg<State::DeltaAngleBias>(x) *= 1e-4;
  seg<State::DeltaVelocityBias>(x) *= 1e-3;
  seg<State::GeomagneticField>(x) = Eigen::Vector3d(20, 2, 45) + 3.0 * seg<State::GeomagneticField>(x);
  seg<State::MagnetometerBias>(x) *= 10.0;
  return x;
}

// J(:,i) = (f(x (+) e_i eps) - f(x (-) e_i eps)) / (2 eps) for a vector function f of the state.
template <int M, class F>
Eigen::Matrix<double, M, kErrorDim> numeric_jacobian(const NominalVector<double>& x, F f, double eps = 1e-6) {
  Eigen::Matrix<double, M, kErrorDim> J;
  for (int i = 0; i < kErrorDim; ++i) {
    NominalVector<double> xp = x, xm = x;
    ErrorVector<double> d = ErrorVector<double>::Zero();
    d(i) = eps;
    inject_error(xp, d);
    inject_error(xm, (-d).eval());
    J.col(i) = (f(xp) - f(xm)) / (2 * eps);
  }
  return J;
}

}  // namespace imunav::test
