// Rauch-Tung-Striebel smoothing over the forward error-state filter: one backward step.
//
// The forward pass keeps, for every interval a -> b between two kept nodes, the transition
// Phi_ab = F_b ... F_a+1 of the propagation sub-steps in it, the prediction (x_b|a, P_b|a) and
// the state after the updates at b (x_b|b, P_b|b). Backwards (Rauch, Tung, Striebel 1965;
// error-state form as in Sola 2017 sec. 7.3):
//   C_a  = P_a|a Phi_ab^T P_b|a^-1
//   dx   = x^s_b (-) x_b|a
//   x^s_a = x_a|a (+) C_a dx
//   P^s_a = P_a|a + C_a (P^s_b - P_b|a) C_a^T
// Across a restart (divergence reset) nothing is carried backwards: x^s_a = x_a|a.
// With one sub-step per interval this is the per-sample recursion. Sub-steps with no update
// in between (x_j|j = x_j|j-1, P_j|j = P_j|j-1) can be left out: for the linearised model the
// product of the per-sample gains C_a ... C_b-1 = P_a|a F_a+1^T P_a+1^-1 P_a+1 F_a+2^T ... P_b|a^-1
// is C_a above, so the interval form gives the same smoothed states at the kept nodes (to
// rounding; test SmootherIntervals.EqualThePerSampleRecursion in tests/system/simulate.cpp).
// How the nodes are kept is the caller's business (the engine replays checkpointed segments).
#pragma once

#include <Eigen/Cholesky>

#include "imunav/fusion/propagation.hpp"
#include "imunav/fusion/scale_factor_propagation.hpp"
#include "imunav/fusion/update.hpp"

namespace imunav::fusion {

// The rows of the error-state transition that are not the identity (theta, p, v: rows 0..8)
// over the states they depend on (theta .. b_dvel: columns 0..14, and with the scale-factor
// layout the six scale states, error columns 21..26, kept here as columns 15..20); a product of
// sub-step transitions keeps this structure (its other rows stay the identity, the field and
// magnetometer-bias columns of rows 0..8 stay zero).
template <class L>
inline constexpr int kNavColumns = 15 + (L::error_dim - kErrorDim);
template <typename T, class L = Marg22>
using NavTransitionOf = Eigen::Matrix<T, 9, kNavColumns<L>>;
template <typename T>
using NavTransition = NavTransitionOf<T, Marg22>;

template <typename T, class L = Marg22>
NavTransitionOf<T, L> nav_transition_identity() {
  NavTransitionOf<T, L> G = NavTransitionOf<T, L>::Zero();
  G.template leftCols<9>().setIdentity();
  return G;
}

// G <- F G: one more sub-step appended to the interval.
template <typename T, int W>
inline void compose_transition(Eigen::Matrix<T, 9, W>& G, const Transition<T>& F) {
  static_assert(State::Orientation::err_idx == 0 && State::Position::err_idx == 3 && State::Velocity::err_idx == 6 &&
                    State::DeltaAngleBias::err_idx == 9 && State::DeltaVelocityBias::err_idx == 12,
                "layout");
  // Rows 0..8 of the sub-step's transition (the entries of transition_matrix(F)) times G, block
  // by block: with G_th, G_p, G_v its row blocks (3 x W) and h = dt / 2,
  //   theta' = A G_th                                     + [0 Th_bth 0]
  //   v'     = V_th G_th + diag(V_p) G_p + G_v            + [0 V_bth V_bv]
  //   p'     = G_p + dt G_v + h (V_th G_th + diag(V_p) G_p) + h [0 V_bth V_bv]
  // (rows 9..14 of G are [0 I], so the bias columns of F add to columns 9..14). The blocks of
  // zeros and identities cost nothing this way (a dense 9 x 9 by 9 x 15 product is 4.5 times the
  // multiplications).
  using Rows = Eigen::Matrix<T, 3, W>;
  const T h = T(0.5) * F.dt;
  const Rows G_th = G.template topRows<3>();
  const Rows G_p = G.template middleRows<3>(3);
  const Rows G_v = G.template bottomRows<3>();
  Rows dv = F.V_p.asDiagonal() * G_p;
  dv.noalias() += F.V_th * G_th;
  dv.template middleCols<3>(9) += F.V_bth;
  dv.template middleCols<3>(12) += F.V_bv;
  G.template topRows<3>().noalias() = F.A * G_th;
  G.template block<3, 3>(0, 9) += F.Th_bth;
  G.template middleRows<3>(3) = G_p + F.dt * G_v + h * dv;
  G.template bottomRows<3>() = G_v + dv;
}

// The same with the scale-factor states: the scale rows of G are the identity, so the
// sub-step's scale columns (scale_factor_propagation.hpp, scale_columns()) add to G's.
template <typename T>
inline void compose_transition(NavTransitionOf<T, ScaleFactors>& G, const Transition<T>& F, const ScaleTransition<T>& S) {
  compose_transition<T, kNavColumns<ScaleFactors>>(G, F);
  G.template rightCols<6>() += scale_columns(F, S);
}

// What the forward pass keeps of one node.
template <typename T, class L = Marg22>
struct RtsNode {
  NavTransitionOf<T, L> G = nav_transition_identity<T, L>();  // from the previous node to this one
  NominalVectorOf<T, L> x_pred, x_post;
  ErrorCovarianceOf<T, L> P_pred, P_post;
  bool reset = false;  // the state was restarted at this node
};

// X <- P^-1 X for P = L L^T (L: the lower triangle of `llt`), X row-major: forward then back
// substitution, each step an update of one 21-wide row of X by another (contiguous in a
// row-major X). For this size it is several times faster than Eigen's general triangular solver,
// which blocks and packs for large matrices.
template <typename T, int N>
inline void cholesky_solve_rows(const Eigen::Matrix<T, N, N>& llt, Eigen::Matrix<T, N, N, Eigen::RowMajor>& X) {
  for (int i = 0; i < N; ++i) {  // L Y = X
    for (int k = 0; k < i; ++k) X.row(i) -= llt(i, k) * X.row(k);
    X.row(i) *= T(1) / llt(i, i);
  }
  for (int i = N - 1; i >= 0; --i) {  // L^T Z = Y
    for (int k = i + 1; k < N; ++k) X.row(i) -= llt(k, i) * X.row(k);
    X.row(i) *= T(1) / llt(i, i);
  }
}

// Smoothed state at node j from node j, node j+1 and the smoothed state at j+1 (in/out).
template <typename T, class L>
inline void rts_step(const RtsNode<T, L>& j, const RtsNode<T, L>& j1, NominalVectorOf<T, L>& xs,
                     ErrorCovarianceOf<T, L>& Ps) {
  constexpr int N = L::error_dim;
  using Cov = ErrorCovarianceOf<T, L>;
  if (j1.reset) {
    xs = j.x_post;
    Ps = j.P_post;
    return;
  }
  // Ct = C^T = P_b|a^-1 Phi P_a|a, row-major. Its right-hand side Phi P_a|a: rows 0..8 are
  // G P_a|a(cols of G, :) = (P_a|a(:, cols of G) G^T)^T (P symmetric), and the first 9 rows of a
  // row-major N x N are the memory of a column-major N x 9; the other rows are P_a|a's.
  using RowMajorCov = Eigen::Matrix<T, N, N, Eigen::RowMajor>;
  RowMajorCov Ct;
  Eigen::Map<Eigen::Matrix<T, N, 9>> top(Ct.data());
  if constexpr (L::scale_factors) {
    top.noalias() = j.P_post.template leftCols<15>() * j1.G.template leftCols<15>().transpose();
    top.noalias() += j.P_post.template rightCols<6>() * j1.G.template rightCols<6>().transpose();
  } else {
    top.noalias() = j.P_post.template leftCols<15>() * j1.G.transpose();
  }
  Ct.template bottomRows<N - 9>() = j.P_post.template bottomRows<N - 9>();
  // A Cholesky factorisation of the predicted covariance (positive definite: the process noise is
  // added to every sub-step), the pivoting LDLT only if that fails.
  const Eigen::LLT<Cov> llt(j1.P_pred);
  if (llt.info() == Eigen::Success) {
    cholesky_solve_rows(llt.matrixLLT(), Ct);
  } else {
    Ct = Eigen::LDLT<Cov>(j1.P_pred).solve(Cov(Ct));
  }
  const ErrorVectorOf<T, L> dx = state_difference(xs, j1.x_pred);
  NominalVectorOf<T, L> x = j.x_post;
  inject_error<T>(x, Ct.transpose() * dx);
  xs = x;
  const Cov P = j.P_post + Ct.transpose() * (Ps - j1.P_pred) * Ct;
  Ps = T(0.5) * (P + P.transpose());
}

}  // namespace imunav::fusion
