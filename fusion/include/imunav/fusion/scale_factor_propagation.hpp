// Propagation with the optional IMU scale-factor states (layout ScaleFactors, state.hpp).
//
// Measurement model, first order in the relative scale errors k_g, k_a (per axis):
//   w_meas = (I + diag(k_g)) w + b_g,   f_meas = (I + diag(k_a)) f + b_a
// so the strapdown step of propagation.hpp runs on the corrected samples
//   w_c = (1 - k_g) o w_meas,   f_c = (1 - k_a) o f_meas      (o: per-axis product)
// and the increments are dtheta = w_c dt - s b_dtheta, dvel = f_c dt - s b_dvel. A scale error
// enters an increment as its bias does, weighted by the sample:
//   d dtheta / d k_g = -diag(w_meas dt) = (d dtheta / d b_dtheta) diag(w_meas / fs)
// (d dtheta / d b_dtheta = -s I, s = dt fs), and likewise for dvel. So the transition's new
// columns are its bias columns times the samples over fs:
//   F_theta,kg = Th_bth diag(w_meas/fs),  F_v,kg = V_bth diag(w_meas/fs),  F_v,ka = V_bv diag(f_meas/fs)
//   F_p,.      = dt/2 F_v,.               (p' = p + (v + v') dt / 2)
// and k_g, k_a are random walks (ScaleFactorNoise, additive per nominal sample).
//
// Covariance, with P = [P11 P12; P21 P22] (21 + 6) and F = [F11 F12; 0 I], F12 = G on the rows
// theta, p, v only:
//   P11' = F11 P11 F11^T + Q11 + G Y^T + A G^T,   A = F11 P12,  Y = P12' = A + G P22
//   P22' = P22 + Q22
// The first term is the 22-state kernel (propagation.hpp) on P's leading block; the rest is small.
// propagate_covariance_scaled_dense() is the reference it must equal.
#pragma once

#include "imunav/fusion/propagation.hpp"

namespace imunav::fusion {

// What the scale states add to a sample's transition: the samples over the nominal rate.
template <typename T>
struct ScaleTransition {
  Vec3<T> D_g;  // w_meas / fs (rad)
  Vec3<T> D_a;  // f_meas / fs (m/s)
};

// The new columns of the transition on the rows theta, p, v (9 x 6: k_g, then k_a).
template <typename T>
Eigen::Matrix<T, 9, 6> scale_columns(const Transition<T>& F, const ScaleTransition<T>& S) {
  Eigen::Matrix<T, 9, 6> G = Eigen::Matrix<T, 9, 6>::Zero();
  G.template block<3, 3>(0, 0) = F.Th_bth * S.D_g.asDiagonal();
  G.template block<3, 3>(6, 0) = F.V_bth * S.D_g.asDiagonal();
  G.template block<3, 3>(6, 3) = F.V_bv * S.D_a.asDiagonal();
  const T h = T(0.5) * F.dt;
  G.template block<3, 6>(3, 0) = h * G.template block<3, 6>(6, 0);
  return G;
}

// Propagates the nominal state of the scale-factor layout over one sample (raw samples in).
template <typename T>
ScaleTransition<T> propagate_nominal_scaled(NominalVectorOf<T, ScaleFactors>& x, const Vec3<T>& f_b,
                                            const Vec3<T>& w_b, T dt, T fs, const Gravity<T>& gravity,
                                            Transition<T>& F) {
  using namespace State;
  const Vec3<T> w_c = w_b - seg<GyroscopeScale>(x).cwiseProduct(w_b);
  const Vec3<T> f_c = f_b - seg<AccelerometerScale>(x).cwiseProduct(f_b);
  NominalVector<T> x22 = x.template head<kNominalDim>();
  propagate_nominal(x22, f_c, w_c, dt, fs, gravity, F);
  x.template head<kNominalDim>() = x22;
  return {w_b / fs, f_b / fs};
}

// The process noise of the scale states (random walks).
template <typename T>
void add_scale_process_noise(ErrorCovarianceOf<T, ScaleFactors>& P, const Transition<T>& F,
                             const ScaleFactorNoise<T>& n, T fs) {
  using namespace State;
  const T a = F.dt * fs;  // additive noises: variance per nominal sample
  cov<GyroscopeScale, GyroscopeScale>(P).diagonal() += a * n.gyroscope_scale_noise;
  cov<AccelerometerScale, AccelerometerScale>(P).diagonal() += a * n.accelerometer_scale_noise;
}

// The full 27x27 transition (reference, tests).
template <typename T>
ErrorCovarianceOf<T, ScaleFactors> transition_matrix_scaled(const Transition<T>& F, const ScaleTransition<T>& S) {
  ErrorCovarianceOf<T, ScaleFactors> M = ErrorCovarianceOf<T, ScaleFactors>::Identity();
  M.template topLeftCorner<kErrorDim, kErrorDim>() = transition_matrix(F);
  M.template block<9, 6>(0, kErrorDim) = scale_columns(F, S);
  return M;
}

// Reference: P <- F P F^T + Q with the dense 27x27 F.
template <typename T>
void propagate_covariance_scaled_dense(ErrorCovarianceOf<T, ScaleFactors>& P, const Transition<T>& F,
                                       const ScaleTransition<T>& S, const ProcessNoise<T>& n,
                                       const ScaleFactorNoise<T>& sn, T fs) {
  const ErrorCovarianceOf<T, ScaleFactors> M = transition_matrix_scaled(F, S);
  P = (M * P * M.transpose()).eval();
  ErrorCovariance<T> P11 = P.template topLeftCorner<kErrorDim, kErrorDim>();
  add_process_noise(P11, F, n, fs);
  P.template topLeftCorner<kErrorDim, kErrorDim>() = P11;
  add_scale_process_noise(P, F, sn, fs);
}

// P <- F P F^T + Q through the 22-state kernel (in place on the leading block; it reads and
// writes nothing else) and the small terms of the header, as plain loops over scalars.
template <typename T>
void propagate_covariance_scaled(ErrorCovarianceOf<T, ScaleFactors>& P, const Transition<T>& F,
                                 const ScaleTransition<T>& S, const ProcessNoise<T>& n, const ScaleFactorNoise<T>& sn,
                                 T fs) {
  constexpr int N0 = kErrorDim;                           // 21
  constexpr int K = ScaleFactors::error_dim - kErrorDim;  // 6
  constexpr int kTop = 9;                                  // theta, p, v
  static_assert(State::Orientation::err_idx == 0 && State::Velocity::err_idx == 6, "theta, p, v lead");
  const Eigen::Matrix<T, 9, 6> G = scale_columns(F, S);
  const T h = T(0.5) * F.dt;
  // A = F11 P12 on the rows theta, p, v (the other rows of F11 P12 are P12's own), from the
  // columns of P12 before anything changes; Y = A + G P22 is the new P12 on those rows.
  T A[kTop][K], Y[kTop][K];
  for (int c = 0; c < K; ++c) {
    const T* col = &P(0, N0 + c);
    IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
      const T xv = transition_row_v(F, i, col);
      A[i][c] = transition_row_theta(F, i, col);
      A[6 + i][c] = xv;
      A[3 + i][c] = col[3 + i] + h * (col[6 + i] + xv);
    }
    const T* p22 = &P(N0, N0 + c);
    for (int i = 0; i < kTop; ++i) {
      T y = A[i][c];
      IMUNAV_UNROLL for (int k = 0; k < K; ++k) y += G(i, k) * p22[k];
      Y[i][c] = y;
    }
  }
  propagate_covariance(P, F, n, fs);  // P11 <- F11 P11 F11^T + Q11
  // P11 += G Y^T + A G^T: rows 0..8 of every column (upper triangle), mirrored. Below row 8,
  // G Y^T is zero and A G^T is the mirror of G A^T = G Y^T there (Y = A = P12 on those rows).
  for (int j = 0; j < N0; ++j) {
    T yrow[K];  // row j of the new P12 (rows >= 9: P12's own, unchanged)
    if (j < kTop) {
      IMUNAV_UNROLL for (int k = 0; k < K; ++k) yrow[k] = Y[j][k];
    } else {
      IMUNAV_UNROLL for (int k = 0; k < K; ++k) yrow[k] = P(j, N0 + k);
    }
    const int last = j < kTop ? j : kTop - 1;
    for (int i = 0; i <= last; ++i) {
      T d = T(0);
      IMUNAV_UNROLL for (int k = 0; k < K; ++k) d += G(i, k) * yrow[k];
      if (j < kTop) {
        IMUNAV_UNROLL for (int k = 0; k < K; ++k) d += A[i][k] * G(j, k);
      }
      const T v = P(i, j) + d;
      P(i, j) = v;
      P(j, i) = v;
    }
  }
  for (int i = 0; i < kTop; ++i)
    IMUNAV_UNROLL for (int c = 0; c < K; ++c) {
      P(i, N0 + c) = Y[i][c];
      P(N0 + c, i) = Y[i][c];
    }
  add_scale_process_noise(P, F, sn, fs);
}

}  // namespace imunav::fusion
