// The column form of the structured covariance propagation P <- F P F^T + Q: column by column
// of P, scalars in registers (targets without SIMD, e.g. the Cortex-M4F). It computes the same
// products as the row form (covariance_kernel_rows.hpp) in another order and must equal
// propagate_covariance_dense() (propagation.hpp, which also picks the kernel for the target).
#pragma once

#include "imunav/fusion/transition.hpp"

namespace imunav::fusion {

// Column form, using the block structure of F (rows/columns theta, p, v change) and the
// symmetry of P, with a = (theta, p, v) and F_a the rows of F for a:
//   X = F_a P (9 x 21), computed column by column from the columns of P (= its rows);
//   P'_ab = X_b for the 12 bias/field columns b (and P'_ba its transpose);
//   P'_aa = X F_a^T, only its upper triangle (lower one mirrored: P' is exactly symmetric).
// Written as plain loops over scalars so that the 3x3 blocks of F stay in registers (on a
// Cortex-M4F much faster than the Eigen expressions; docs/performance.md).
// P may be the storage of a larger layout (S >= 21, state.hpp ScaleFactors): only its leading
// 21 x 21 block is read and written.
template <typename T, int S>
void propagate_covariance_columns(Eigen::Matrix<T, S, S>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  constexpr int N = kErrorDim;
  static_assert(S >= N, "the 21 error states lead the storage");
  constexpr int kTop = Velocity::err_idx + Velocity::err_dim;  // theta, p, v are the first 9
  static_assert(Orientation::err_idx == 0 && Position::err_idx == 3 && Velocity::err_idx == 6 &&
                    DeltaAngleBias::err_idx == 9 && DeltaVelocityBias::err_idx == 12,
                "the structured propagation assumes theta, p, v, b_dtheta, b_dvel lead the error state");
  constexpr int th = 0, pp = 3, vv = 6, bv = 12;
  const T h = T(0.5) * F.dt;

  // X = F_a P, column j of X from column j of P. Only its columns 0..14 are kept in X (the
  // leading block needs them); for the trailing columns j >= 9 the rows go straight into the
  // upper triangle of P, which no later column reads. Rows p, v first: they read the old
  // theta rows, which the second pass then overwrites.
  Eigen::Matrix<T, kTop, bv + 3, Eigen::RowMajor> X;  // row-major: the rows are read below
  {
    for (int j = 0; j < N; ++j) {
      const T* c = &P(0, j);
      T xp[3], xv[3];
      IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
        xv[i] = transition_row_v(F, i, c);
        xp[i] = c[pp + i] + h * (c[vv + i] + xv[i]);
      }
      if (j < bv + 3) {
        IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
          X(vv + i, j) = xv[i];
          X(pp + i, j) = xp[i];
        }
      }
      if (j >= kTop) {
        IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
          P(vv + i, j) = xv[i];
          P(pp + i, j) = xp[i];
        }
      }
    }
  }
  {
    for (int j = 0; j < N; ++j) {
      const T* c = &P(0, j);
      T xt[3];
      IMUNAV_UNROLL for (int i = 0; i < 3; ++i) xt[i] = transition_row_theta(F, i, c);
      if (j < bv + 3) {
        IMUNAV_UNROLL for (int i = 0; i < 3; ++i) X(th + i, j) = xt[i];
      }
      if (j >= kTop) {
        IMUNAV_UNROLL for (int i = 0; i < 3; ++i) P(th + i, j) = xt[i];
      }
    }
  }

  // P'_aa(r, s) = X(r, :) . F_a(s, :) for s >= r (the sparse rows of transition_row_*()).
  // Rows theta need the theta, p and v columns, rows p the p and v columns, rows v the v ones.
  for (int r = 0; r < kTop; ++r) {
    const T* x = &X(r, 0);
    if (r < pp) {
      for (int i = r; i < 3; ++i) P(r, th + i) = transition_row_theta(F, i, x);
    }
    IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
      const T yv = transition_row_v(F, i, x);
      if (vv + i >= r) P(r, vv + i) = yv;
      if (pp + i >= r) P(r, pp + i) = x[pp + i] + h * (x[vv + i] + yv);
    }
  }
  // The lower triangle (columns 0..8) from the upper one.
  for (int r = 0; r < kTop; ++r)
    for (int s = r + 1; s < N; ++s) P(s, r) = P(r, s);
  add_process_noise(P, F, n, fs);
}

}  // namespace imunav::fusion
