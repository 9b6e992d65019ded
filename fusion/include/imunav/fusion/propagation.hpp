// Strapdown propagation of the nominal state and of the error covariance over one IMU sample.
//
// Nominal model over [t_k-1, t_k], dt = t_k - t_k-1, s = dt fs (1 at the nominal rate):
//   dtheta = w_b dt - s b_dtheta                 bias-corrected delta angle
//   dvel   = f_b dt - s b_dvel                   bias-corrected delta velocity
//   u      = dvel + 1/2 dtheta x dvel            rotation of dvel to mid-interval (2nd order)
//   q'     = q (x) Exp(dtheta)
//   v'     = v + R_nb u + g_n(p) dt
//   p'     = p + (v + v') dt / 2
// Error-state transition (body-frame attitude error, Sola 2017 sec. 7 with our increments);
// only these blocks differ from the identity:
//   dtheta' = Exp(-dtheta) dtheta - s Jr(dtheta) db_dtheta
//   dv'     = dv + G dt dp - R[u]x dtheta + s/2 R[dvel]x db_dtheta - s R (I + 1/2[dtheta]x) db_dvel
//   dp'     = dp + (dv + dv') dt / 2        (G = diag(gravity gradient))
// The covariance is propagated through these blocks (about 1.4k multiply-adds instead of the
// 18.5k of a dense 21x21 F P F^T); propagate_covariance_dense() is the reference it must equal.
#pragma once

#include "imunav/fusion/loops.hpp"
#include "imunav/fusion/process_noise.hpp"
#include "imunav/fusion/rotation.hpp"

namespace imunav::fusion {

// The non-identity blocks of the error-state transition F of one sample.
template <typename T>
struct Transition {
  Mat3<T> A;        // d dtheta' / d dtheta
  Mat3<T> Th_bth;   // d dtheta' / d b_dtheta
  Mat3<T> V_th;     // d v' / d dtheta
  Mat3<T> V_bth;    // d v' / d b_dtheta
  Mat3<T> V_bv;     // d v' / d b_dvel
  Vec3<T> V_p;      // d v' / d p (diagonal)
  Mat3<T> R_nb;     // attitude at the start of the interval
  T dt;
  T s;              // dt * fs
};

// Propagates the nominal state x over one sample; writes the transition's blocks to F.
template <typename T>
void propagate_nominal(NominalVector<T>& x, const Vec3<T>& f_b, const Vec3<T>& w_b, T dt, T fs,
                       const Gravity<T>& gravity, Transition<T>& F) {
  using S = State::Orientation;
  F.dt = dt;
  F.s = dt * fs;
  const Vec3<T> dtheta = w_b * dt - F.s * seg<State::DeltaAngleBias>(x);
  const Vec3<T> dvel = f_b * dt - F.s * seg<State::DeltaVelocityBias>(x);
  const Quat<T> q = quat_from_vec<T>(seg<S>(x));
  F.R_nb = q.toRotationMatrix();
  const Vec3<T> u = dvel + T(0.5) * dtheta.cross(dvel);

  const Vec3<T> p = seg<State::Position>(x);
  const Vec3<T> v = seg<State::Velocity>(x);
  const Vec3<T> v1 = v + F.R_nb * u + gravity.at(p) * dt;
  seg<State::Position>(x) = p + T(0.5) * dt * (v + v1);
  seg<State::Velocity>(x) = v1;
  const Quat<T> dq = quat_exp(dtheta);
  seg<S>(x) = vec_from_quat<T>(normalize_near_unit<T>(q * dq));

  F.A = dq.toRotationMatrix().transpose();
  F.Th_bth = right_jacobian<T>(dtheta, -F.s);
  F.V_th = mul_skew<T>(F.R_nb, -u);                                  // -R [u]x
  F.V_bth = mul_skew<T>(F.R_nb, (T(0.5) * F.s) * dvel);              // s/2 R [dvel]x
  F.V_bv = mul_skew<T>(F.R_nb, -F.s, (T(-0.5) * F.s) * dtheta);      // -s R (I + 1/2 [dtheta]x)
  F.V_p = gravity.gradient * dt;
}
// As above, returning the transition.
template <typename T>
Transition<T> propagate_nominal(NominalVector<T>& x, const Vec3<T>& f_b, const Vec3<T>& w_b, T dt, T fs,
                                const Gravity<T>& gravity) {
  Transition<T> F;
  propagate_nominal(x, f_b, w_b, dt, fs, gravity, F);
  return F;
}

// Adds the discrete process noise of one sample (semantics in process_noise.hpp).
template <typename T>
void add_process_noise(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  const T k = F.dt / fs;      // multiplicative noises: variance * dt / fs
  const T a = F.dt * fs;      // additive noises: variance per nominal sample
  cov<Orientation, Orientation>(P).diagonal() += k * n.gyroscope_noise;
  const Mat3<T> Qv = F.R_nb * (k * n.accelerometer_noise).asDiagonal() * F.R_nb.transpose();
  IMUNAV_UNROLL for (int i = 0; i < 3; ++i)
    IMUNAV_UNROLL for (int j = i; j < 3; ++j) {
      // One sum written to both triangles: P stays exactly symmetric whatever the compiler
      // contracts into fused multiply-adds.
      const T p = P(Velocity::err_idx + i, Velocity::err_idx + j) + T(0.5) * (Qv(i, j) + Qv(j, i));
      P(Velocity::err_idx + i, Velocity::err_idx + j) = p;
      P(Velocity::err_idx + j, Velocity::err_idx + i) = p;
    }
  cov<DeltaAngleBias, DeltaAngleBias>(P).diagonal() += k * n.gyroscope_bias_noise;
  cov<DeltaVelocityBias, DeltaVelocityBias>(P).diagonal() += k * n.accelerometer_bias_noise;
  cov<GeomagneticField, GeomagneticField>(P).diagonal() += a * n.geomagnetic_vector_noise;
  cov<MagnetometerBias, MagnetometerBias>(P).diagonal() += a * n.magnetometer_bias_noise;
}

// P <- F P F^T + Q, using the block structure of F (rows/columns theta, p, v change) and the
// symmetry of P. Two kernels compute the same products in a different order:
//   propagate_covariance_columns: column by column of P, scalars in registers (MCUs, no SIMD);
//   propagate_covariance_rows:    row by row of F_a P as sums of whole rows of P (SIMD hosts).
// propagate_covariance() picks the one for the target; both are tested against the dense
// reference. Column form, with a = (theta, p, v) and F_a the rows of F for a:
//   X = F_a P (9 x 21), computed column by column from the columns of P (= its rows);
//   P'_ab = X_b for the 12 bias/field columns b (and P'_ba its transpose);
//   P'_aa = X F_a^T, only its upper triangle (lower one mirrored: P' is exactly symmetric).
// About 1.5k multiply-adds; written as plain loops over scalars so that the 3x3 blocks of F
// stay in registers (on a Cortex-M4F this is about 3x faster than the Eigen expressions).
template <typename T>
void propagate_covariance_columns(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  constexpr int N = kErrorDim;
  constexpr int kTop = Velocity::err_idx + Velocity::err_dim;  // theta, p, v are the first 9
  static_assert(Orientation::err_idx == 0 && Position::err_idx == 3 && Velocity::err_idx == 6 &&
                    DeltaAngleBias::err_idx == 9 && DeltaVelocityBias::err_idx == 12,
                "the structured propagation assumes theta, p, v, b_dtheta, b_dvel lead the error state");
  constexpr int th = 0, pp = 3, vv = 6, bth = 9, bv = 12;
  const T h = T(0.5) * F.dt;

  // X = F_a P, column j of X from column j of P. Only its columns 0..14 are kept in X (the
  // leading block needs them); for the trailing columns j >= 9 the rows go straight into the
  // upper triangle of P, which no later column reads. Rows p, v first: they read the old
  // theta rows, which the second pass then overwrites.
  Eigen::Matrix<T, kTop, bv + 3, Eigen::RowMajor> X;  // row-major: the rows are read below
  {
    const Mat3<T>& Vt = F.V_th;
    const Mat3<T>& Vb = F.V_bth;
    const Mat3<T>& Vv = F.V_bv;
    const Vec3<T>& D = F.V_p;
    for (int j = 0; j < N; ++j) {
      const T* c = &P(0, j);
      T xp[3], xv[3];
      IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
        xv[i] = c[vv + i] + D(i) * c[pp + i] + Vt(i, 0) * c[th] + Vt(i, 1) * c[th + 1] + Vt(i, 2) * c[th + 2] +
                Vb(i, 0) * c[bth] + Vb(i, 1) * c[bth + 1] + Vb(i, 2) * c[bth + 2] + Vv(i, 0) * c[bv] +
                Vv(i, 1) * c[bv + 1] + Vv(i, 2) * c[bv + 2];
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
    const Mat3<T>& A = F.A;
    const Mat3<T>& Tb = F.Th_bth;
    for (int j = 0; j < N; ++j) {
      const T* c = &P(0, j);
      T xt[3];
      IMUNAV_UNROLL for (int i = 0; i < 3; ++i)
        xt[i] = A(i, 0) * c[th] + A(i, 1) * c[th + 1] + A(i, 2) * c[th + 2] + Tb(i, 0) * c[bth] +
                Tb(i, 1) * c[bth + 1] + Tb(i, 2) * c[bth + 2];
      if (j < bv + 3) {
        IMUNAV_UNROLL for (int i = 0; i < 3; ++i) X(th + i, j) = xt[i];
      }
      if (j >= kTop) {
        IMUNAV_UNROLL for (int i = 0; i < 3; ++i) P(th + i, j) = xt[i];
      }
    }
  }

  // P'_aa(r, s) = X(r, :) . F_a(s, :) for s >= r; row s of F_a is sparse:
  //   theta_i: A(i,:) on theta, Th_bth(i,:) on b_dtheta
  //   v_i:     e(v_i) + V_p(i) e(p_i) + V_th(i,:) on theta + V_bth(i,:) on b_dtheta + V_bv(i,:) on b_dvel
  //   p_i:     e(p_i) + h (e(v_i) + row v_i)
  // Rows theta need the theta, p and v columns, rows p the p and v columns, rows v the v ones.
  auto y_theta = [&](const T* x, int i) {
    return F.A(i, 0) * x[th] + F.A(i, 1) * x[th + 1] + F.A(i, 2) * x[th + 2] + F.Th_bth(i, 0) * x[bth] +
           F.Th_bth(i, 1) * x[bth + 1] + F.Th_bth(i, 2) * x[bth + 2];
  };
  auto y_v = [&](const T* x, int i) {
    return x[vv + i] + F.V_p(i) * x[pp + i] + F.V_th(i, 0) * x[th] + F.V_th(i, 1) * x[th + 1] +
           F.V_th(i, 2) * x[th + 2] + F.V_bth(i, 0) * x[bth] + F.V_bth(i, 1) * x[bth + 1] +
           F.V_bth(i, 2) * x[bth + 2] + F.V_bv(i, 0) * x[bv] + F.V_bv(i, 1) * x[bv + 1] + F.V_bv(i, 2) * x[bv + 2];
  };
  for (int r = 0; r < kTop; ++r) {
    const T* x = &X(r, 0);
    if (r < pp) {
      for (int i = r; i < 3; ++i) P(r, th + i) = y_theta(x, i);
    }
    IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
      const T yv = y_v(x, i);
      if (vv + i >= r) P(r, vv + i) = yv;
      if (pp + i >= r) P(r, pp + i) = x[pp + i] + h * (x[vv + i] + yv);
    }
  }
  // The lower triangle (columns 0..8) from the upper one.
  for (int r = 0; r < kTop; ++r)
    for (int s = r + 1; s < N; ++s) P(s, r) = P(r, s);
  add_process_noise(P, F, n, fs);
}

// Row form of the same product. Row r of X = F_a P is sum_k F(r,k) P(k,:), and P(k,:) is the
// contiguous column k of the symmetric P: every row of X is a few AXPYs over 21 contiguous
// elements, which the compiler vectorises (about 1.2k of the 1.5k multiply-adds). The leading
// block P'_aa = X F_a^T is then formed from the columns of X as 9-wide AXPYs (upper triangle,
// mirrored; 11 % faster on the host than scalar dot products over its rows), and the cross
// blocks P'_ab = X_b, P'_ba = X_b^T are copied.
template <typename T>
void propagate_covariance_rows(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  constexpr int N = kErrorDim;
  constexpr int kTop = Velocity::err_idx + Velocity::err_dim;
  static_assert(Orientation::err_idx == 0 && Position::err_idx == 3 && Velocity::err_idx == 6 &&
                    DeltaAngleBias::err_idx == 9 && DeltaVelocityBias::err_idx == 12,
                "the structured propagation assumes theta, p, v, b_dtheta, b_dvel lead the error state");
  constexpr int th = 0, pp = 3, vv = 6, bth = 9, bv = 12;
  constexpr int kStride = (N + 7) / 8 * 8;  // rows of X padded to whole SIMD registers
  const T h = T(0.5) * F.dt;
  alignas(64) T X[kTop][kStride];
  const T* row[bv + 3];  // row[k][j] = P(k, j) = P(j, k)
  for (int k = 0; k < bv + 3; ++k) row[k] = &P(0, k);

  for (int i = 0; i < 3; ++i) {
    const T a0 = F.A(i, 0), a1 = F.A(i, 1), a2 = F.A(i, 2);
    const T b0 = F.Th_bth(i, 0), b1 = F.Th_bth(i, 1), b2 = F.Th_bth(i, 2);
    T* x_th = X[th + i];
    for (int j = 0; j < N; ++j)
      x_th[j] = a0 * row[th][j] + a1 * row[th + 1][j] + a2 * row[th + 2][j] + b0 * row[bth][j] +
                b1 * row[bth + 1][j] + b2 * row[bth + 2][j];
    const T d = F.V_p(i), t0 = F.V_th(i, 0), t1 = F.V_th(i, 1), t2 = F.V_th(i, 2);
    const T e0 = F.V_bth(i, 0), e1 = F.V_bth(i, 1), e2 = F.V_bth(i, 2);
    const T g0 = F.V_bv(i, 0), g1 = F.V_bv(i, 1), g2 = F.V_bv(i, 2);
    const T* r_v = row[vv + i];
    const T* r_p = row[pp + i];
    T* x_v = X[vv + i];
    T* x_p = X[pp + i];
    for (int j = 0; j < N; ++j) {
      const T v = r_v[j] + d * r_p[j] + t0 * row[th][j] + t1 * row[th + 1][j] + t2 * row[th + 2][j] +
                  e0 * row[bth][j] + e1 * row[bth + 1][j] + e2 * row[bth + 2][j] + g0 * row[bv][j] +
                  g1 * row[bv + 1][j] + g2 * row[bv + 2][j];
      x_v[j] = v;
      x_p[j] = r_p[j] + h * (r_v[j] + v);
    }
  }

  // P'_aa = X F_a^T by columns, from XT(k, :) = X(:, k): the 15 leading columns of X as
  // 9-vectors over the rows theta, p, v. Column s of P'_aa sums the XT rows that row s of F_a
  // weighs (the rows of F_a as in the column form), as 9-wide AXPYs, with the terms in the order
  // of the column form's y_theta / y_v (the scalar dot products this replaced gave bit-identical
  // results over 20,000 random steps in double and float). Only the upper triangle is written
  // (and mirrored).
  constexpr int kLead = bv + 3;
  constexpr int kW = (kTop + 7) / 8 * 8;
  alignas(64) T XT[kLead][kW];
  for (int r = 0; r < kTop; ++r)
    for (int k = 0; k < kLead; ++k) XT[k][r] = X[r][k];
  alignas(64) T YC[kTop][kW];  // YC[s][r] = P'(r, s)
  for (int i = 0; i < 3; ++i) {
    const T a0 = F.A(i, 0), a1 = F.A(i, 1), a2 = F.A(i, 2);
    const T b0 = F.Th_bth(i, 0), b1 = F.Th_bth(i, 1), b2 = F.Th_bth(i, 2);
    const T d = F.V_p(i), t0 = F.V_th(i, 0), t1 = F.V_th(i, 1), t2 = F.V_th(i, 2);
    const T e0 = F.V_bth(i, 0), e1 = F.V_bth(i, 1), e2 = F.V_bth(i, 2);
    const T g0 = F.V_bv(i, 0), g1 = F.V_bv(i, 1), g2 = F.V_bv(i, 2);
    T* y_th = YC[th + i];
    T* y_v = YC[vv + i];
    T* y_p = YC[pp + i];
    for (int r = 0; r < kTop; ++r) {
      y_th[r] = a0 * XT[th][r] + a1 * XT[th + 1][r] + a2 * XT[th + 2][r] + b0 * XT[bth][r] + b1 * XT[bth + 1][r] +
                b2 * XT[bth + 2][r];
      const T v = XT[vv + i][r] + d * XT[pp + i][r] + t0 * XT[th][r] + t1 * XT[th + 1][r] + t2 * XT[th + 2][r] +
                  e0 * XT[bth][r] + e1 * XT[bth + 1][r] + e2 * XT[bth + 2][r] + g0 * XT[bv][r] + g1 * XT[bv + 1][r] +
                  g2 * XT[bv + 2][r];
      y_v[r] = v;
      y_p[r] = XT[pp + i][r] + h * (XT[vv + i][r] + v);
    }
  }
  for (int r = 0; r < kTop; ++r) {
    for (int s = r; s < kTop; ++s) P(r, s) = P(s, r) = YC[s][r];
    T* col_r = &P(0, r);
    for (int j = kTop; j < N; ++j) {
      col_r[j] = X[r][j];
      P(r, j) = X[r][j];
    }
  }
  add_process_noise(P, F, n, fs);
}

// The kernel for the target: the row form where Eigen vectorises (SIMD hosts), the column form
// otherwise (the Cortex-M4F build defines EIGEN_DONT_VECTORIZE).
template <typename T>
void propagate_covariance(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
#if defined(EIGEN_VECTORIZE)
  propagate_covariance_rows(P, F, n, fs);
#else
  propagate_covariance_columns(P, F, n, fs);
#endif
}

// The full 21x21 transition matrix (for the dense reference, tests and benchmarks).
template <typename T>
ErrorCovariance<T> transition_matrix(const Transition<T>& F) {
  using namespace State;
  ErrorCovariance<T> M = ErrorCovariance<T>::Identity();
  cov<Orientation, Orientation>(M) = F.A;
  cov<Orientation, DeltaAngleBias>(M) = F.Th_bth;
  cov<Velocity, Orientation>(M) = F.V_th;
  cov<Velocity, DeltaAngleBias>(M) = F.V_bth;
  cov<Velocity, DeltaVelocityBias>(M) = F.V_bv;
  cov<Velocity, Position>(M) = F.V_p.asDiagonal();
  const T h = T(0.5) * F.dt;
  cov<Position, Orientation>(M) = h * F.V_th;
  cov<Position, DeltaAngleBias>(M) = h * F.V_bth;
  cov<Position, DeltaVelocityBias>(M) = h * F.V_bv;
  cov<Position, Position>(M) = Mat3<T>::Identity() + h * Mat3<T>(F.V_p.asDiagonal());
  cov<Position, Velocity>(M) = F.dt * Mat3<T>::Identity();
  return M;
}

// Reference implementation: P <- F P F^T + Q with the dense F.
template <typename T>
void propagate_covariance_dense(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  const ErrorCovariance<T> M = transition_matrix(F);
  P = (M * P * M.transpose()).eval();
  add_process_noise(P, F, n, fs);
}

}  // namespace imunav::fusion
