// Repair of an error covariance that rounding or a bad update left non-finite or not positive.
//
// The cheap necessary conditions of a covariance are checked first (finite, positive diagonal,
// every 2x2 principal minor non-negative); only when one fails is P made symmetric with finite
// entries and its eigenvalues raised to at least `floor` (an eigendecomposition, fixed size).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "imunav/fusion/state.hpp"

namespace imunav::fusion {

// The cheap necessary conditions: finite positive diagonal, every 2x2 principal minor >= 0
// (P_ij^2 <= P_ii P_jj, which also makes P_ij finite; a NaN fails every comparison). Counted
// without early exits so that the column loops vectorise: a filter may run this after every
// update, on the filter's own P (no copy: 3.5 kB in double, 1.7 kB on the Cortex-M4's stack).
template <typename T, int N>
bool covariance_needs_repair(const Eigen::Matrix<T, N, N>& P) {
  T d[N];
  int bad = 0;
  for (int i = 0; i < N; ++i) {
    d[i] = P(i, i);
    bad += !(d[i] > 0 && d[i] < std::numeric_limits<T>::infinity());
  }
  for (int j = 0; j < N; ++j) {
    const T lim = d[j] * T(1 + 1e-9);
    const T* c = &P(0, j);
    for (int i = 0; i < N; ++i) bad += !(c[i] * c[i] <= d[i] * lim);
  }
  return bad != 0;
}

// Returns true when P failed a condition and was repaired, false when it was left alone.
template <typename T, int N>
bool repair_covariance(Eigen::Matrix<T, N, N>& P, T floor = T(1e-30)) {
  if (!covariance_needs_repair(P)) return false;
  // Non-finite entries carry no information: no correlation, the floor variance on the diagonal.
  for (int i = 0; i < P.rows(); ++i)
    for (int j = 0; j < P.cols(); ++j)
      if (!std::isfinite(P(i, j))) P(i, j) = i == j ? floor : T(0);
  using Cov = Eigen::Matrix<T, N, N>;
  const Cov S = T(0.5) * (P + P.transpose());
  const Eigen::SelfAdjointEigenSolver<Cov> es(S);
  if (es.info() != Eigen::Success) {
    P = S.diagonal().cwiseMax(floor).asDiagonal();
    return true;
  }
  const Eigen::Matrix<T, N, 1> lambda = es.eigenvalues().cwiseMax(floor);
  P = es.eigenvectors() * lambda.asDiagonal() * es.eigenvectors().transpose();
  P = T(0.5) * (P + P.transpose());
  for (int i = 0; i < P.rows(); ++i) P(i, i) = std::max(P(i, i), floor);
  return true;
}

}  // namespace imunav::fusion
