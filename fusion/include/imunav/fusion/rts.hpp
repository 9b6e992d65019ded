// Rauch-Tung-Striebel smoothing over the forward error-state filter: one backward step.
//
// The forward pass keeps, for every propagation sub-step j -> j+1, the transition F_j, the
// prediction (x_j+1|j, P_j+1|j) and the state after the updates at j+1 (x_j+1|j+1, P_j+1|j+1).
// Backwards (Rauch, Tung, Striebel 1965; error-state form as in Sola 2017 sec. 7.3):
//   C_j  = P_j|j F_j^T P_j+1|j^-1
//   dx   = x^s_j+1 (-) x_j+1|j
//   x^s_j = x_j|j (+) C_j dx
//   P^s_j = P_j|j + C_j (P^s_j+1 - P_j+1|j) C_j^T
// Across a restart (divergence reset) nothing is carried backwards: x^s_j = x_j|j.
// How the nodes are kept is the caller's business (the engine replays checkpointed segments).
#pragma once

#include <Eigen/Cholesky>

#include "imunav/fusion/propagation.hpp"
#include "imunav/fusion/update.hpp"

namespace imunav::fusion {

// What the forward pass keeps of one propagation sub-step.
template <typename T>
struct RtsNode {
  Transition<T> F{};  // from the previous node to this one
  NominalVector<T> x_pred, x_post;
  ErrorCovariance<T> P_pred, P_post;
  bool reset = false;  // the state was restarted at this node
};

// Smoothed state at node j from node j, node j+1 and the smoothed state at j+1 (in/out).
template <typename T>
inline void rts_step(const RtsNode<T>& j, const RtsNode<T>& j1, NominalVector<T>& xs, ErrorCovariance<T>& Ps) {
  if (j1.reset) {
    xs = j.x_post;
    Ps = j.P_post;
    return;
  }
  const ErrorCovariance<T> Phi = transition_matrix(j1.F);
  const ErrorCovariance<T> FP = Phi * j.P_post;  // = (P_j|j F^T)^T
  const Eigen::LDLT<ErrorCovariance<T>> ldlt(j1.P_pred);
  const ErrorCovariance<T> C = ldlt.solve(FP).transpose();
  const ErrorVector<T> dx = state_difference(xs, j1.x_pred);
  NominalVector<T> x = j.x_post;
  inject_error<T>(x, C * dx);
  xs = x;
  const ErrorCovariance<T> P = j.P_post + C * (Ps - j1.P_pred) * C.transpose();
  Ps = T(0.5) * (P + P.transpose());
}

}  // namespace imunav::fusion
