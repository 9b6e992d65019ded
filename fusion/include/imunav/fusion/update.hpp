// The one generic measurement update of the error-state filter.
//
// Given a measurement model's residual r = z - h(x), Jacobian H = dh/d dx (M x N, N = 21 or the
// 27 of the scale-factor layout, state.hpp) and noise R:
//   S   = H P H^T + R                     innovation covariance
//   NIS = r^T S^-1 r                      compared with a chi-square gate (M dof)
//   K   = P H^T S^-1,  dx = K r
//   P   = (I - K H) P (I - K H)^T + K R K^T          (for this optimal K: P - K S K^T),
//                                          evaluated in square-root form P - W W^T
//                                          (W = P H^T L^-T, S = L L^T)
//   x   = x (+) dx                         error injection (boxplus on the quaternion)
//   P   = G P G^T,  G = blockdiag(I - 1/2 [dtheta]x, I)   reset of the body-frame attitude
//                                          error (Sola 2017 eq. 287 for the local error)
// A gated or numerically failed update leaves x and P untouched and says so in its result.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "imunav/fusion/loops.hpp"
#include "imunav/fusion/rotation.hpp"

namespace imunav::fusion {

enum class UpdateStatus { Accepted, Gated, NumericalFailure };

template <typename T, int M>
struct UpdateResult {
  Eigen::Matrix<T, M, 1> residual = Eigen::Matrix<T, M, 1>::Zero();  // z - h(x) before the update
  Eigen::Matrix<T, M, M> S = Eigen::Matrix<T, M, M>::Zero();         // residual covariance
  T nis = T(0);
  UpdateStatus status = UpdateStatus::NumericalFailure;
  bool accepted() const { return status == UpdateStatus::Accepted; }
};

template <typename T, int M>
using Jacobian = Eigen::Matrix<T, M, kErrorDim>;

// Block masks of a Jacobian's columns (measurements/model.hpp): bit b is error-state block b.
static_assert(kErrorDim % 3 == 0, "every error-state block has three elements");
inline constexpr int kBlocks = kErrorDim / 3;
inline constexpr std::uint32_t kAllBlocks = (1u << kBlocks) - 1u;
template <int N>
constexpr std::uint32_t all_blocks() {
  static_assert(N % 3 == 0 && N / 3 < 32, "blocks of three");
  return (1u << (N / 3)) - 1u;
}
template <class B>
constexpr std::uint32_t block_bit() {
  static_assert(B::err_dim == 3 && B::err_idx % 3 == 0, "a block of three");
  return 1u << (B::err_idx / 3);
}

// x (+) dx on the whole nominal state (any layout: every block after the quaternion is a vector).
template <typename T, int NX, int N>
void inject_error(Eigen::Matrix<T, NX, 1>& x, const Eigen::Matrix<T, N, 1>& dx) {
  using namespace State;
  static_assert(NX - Orientation::dim == N - Orientation::err_dim, "a layout's vector blocks");
  const Quat<T> q = quat_from_vec<T>(seg<Orientation>(x));
  seg<Orientation>(x) = vec_from_quat<T>(boxplus<T>(q, err<Orientation>(dx)));
  x.template tail<NX - Orientation::dim>() += dx.template tail<N - Orientation::err_dim>();
}
// The same for an expression (evaluated once).
template <typename T, int NX, class D>
void inject_error(Eigen::Matrix<T, NX, 1>& x, const Eigen::MatrixBase<D>& dx) {
  const Eigen::Matrix<T, D::RowsAtCompileTime, 1> d = dx;
  inject_error<T, NX, D::RowsAtCompileTime>(x, d);
}

// x1 (-) x0 on the whole nominal state (inverse of inject_error).
template <typename T, int NX>
Eigen::Matrix<T, NX - 1, 1> state_difference(const Eigen::Matrix<T, NX, 1>& x1, const Eigen::Matrix<T, NX, 1>& x0) {
  using namespace State;
  constexpr int N = NX - 1;
  Eigen::Matrix<T, N, 1> dx;
  err<Orientation>(dx) = boxminus<T>(quat_from_vec<T>(seg<Orientation>(x1)), quat_from_vec<T>(seg<Orientation>(x0)));
  dx.template tail<N - Orientation::err_dim>() =
      x1.template tail<NX - Orientation::dim>() - x0.template tail<NX - Orientation::dim>();
  return dx;
}

// How the covariance is updated.
//   Joseph:      (I - KH) P (I - KH)^T + K R K^T, evaluated in its expanded form
//                P - K B^T - B K^T + K S K^T with B = P H^T and S = H B + R computed separately,
//                so that rounding in K does not enter P to first order (the default).
//   OptimalGain: P - K S K^T = P - W W^T with W = B L^-T (S = L L^T): algebraically the same
//                for the optimal gain used here, and cheaper; for targets where every
//                instruction counts (bench/mcu reports both, docs/performance.md).
enum class CovarianceUpdate { Joseph, OptimalGain };

// Joseph-form covariance update in its expanded form, P <- P - K B^T - B K^T + K S K^T, with
// B = P H^T, S = L L^T and K = B S^-1 (row i: L^-T L^-1 B(i, :)^T). K, B and K S are held by
// columns so that the column updates of P are contiguous (vectorised on hosts); the upper
// triangle is computed and mirrored, so P stays exactly symmetric. Called before B is turned
// into W in place, so the caller needs no copy of B.
template <typename T, int M, int N, class Rows>
void joseph_covariance_update(Eigen::Matrix<T, N, N>& P, const Rows& B, const Eigen::Matrix<T, M, M>& L,
                              const T (&inv_diag)[M], const Eigen::Matrix<T, M, M>& S) {
  Eigen::Matrix<T, N, M> K, Bc, KS;
  for (int i = 0; i < N; ++i) {
    T k[M];
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) {  // L^-1 b
      T v = B(i, m);
      IMUNAV_UNROLL for (int l = 0; l < m; ++l) v -= L(m, l) * k[l];
      k[m] = v * inv_diag[m];
    }
    IMUNAV_UNROLL for (int m = M - 1; m >= 0; --m) {  // L^-T (L^-1 b)
      T v = k[m];
      IMUNAV_UNROLL for (int l = m + 1; l < M; ++l) v -= L(l, m) * k[l];
      k[m] = v * inv_diag[m];
    }
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) {
      K(i, m) = k[m];
      Bc(i, m) = B(i, m);
      T ks = T(0);
      IMUNAV_UNROLL for (int l = 0; l < M; ++l) ks += k[l] * S(l, m);
      KS(i, m) = ks;
    }
  }
  for (int j = 0; j < N; ++j) {
    T bj[M], kj[M];
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) {
      bj[m] = Bc(j, m);
      kj[m] = K(j, m);
    }
    T* pc = &P(0, j);
    for (int i = 0; i <= j; ++i) {
      T a = pc[i];
      IMUNAV_UNROLL for (int m = 0; m < M; ++m) a -= K(i, m) * bj[m] + Bc(i, m) * kj[m] - KS(i, m) * kj[m];
      pc[i] = a;
    }
  }
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < j; ++i) P(j, i) = P(i, j);
}

// The update with S = L L^T (Cholesky), W = P H^T L^-T and z = L^-1 r:
//   NIS = z.z,   dx = K r = W z,   P as chosen above,
// evaluated as plain loops over the nonzero blocks of H and the upper triangle of P (P stays
// exactly symmetric).
// nonzero_blocks / identity_blocks (model.hpp): the column blocks of H that may be nonzero and
// those that are exactly the identity (used for M = 3); the defaults make no assumption.
template <typename T, int M, int NX, int N>
UpdateResult<T, M> kalman_update(Eigen::Matrix<T, NX, 1>& x, Eigen::Matrix<T, N, N>& P,
                                 const Eigen::Matrix<T, M, 1>& r, const Eigen::Matrix<T, M, N>& H,
                                 const Eigen::Matrix<T, M, M>& R, T gate_nis,
                                 std::uint32_t nonzero_blocks = all_blocks<N>(), std::uint32_t identity_blocks = 0,
                                 CovarianceUpdate form = CovarianceUpdate::Joseph) {
  using namespace State;
  constexpr int kLayoutBlocks = N / 3;
  UpdateResult<T, M> out;
  out.residual = r;
  if (M != 3) identity_blocks = 0;
  identity_blocks &= nonzero_blocks;

  // B = P H^T (N x M, row-major) over the nonzero blocks (P(i, c) read as P(c, i): contiguous);
  // S = H B + R.
  using Rows = Eigen::Matrix<T, N, M, M == 1 ? Eigen::ColMajor : Eigen::RowMajor>;
  Rows B;
  Eigen::Matrix<T, M, M> S = R;
  // The first nonzero block assigns B, the others add to it (no zero fill and re-read).
  auto add_block = [&](int c0, bool identity, auto assign) {
    constexpr bool kAssign = decltype(assign)::value;
    if (identity) {
      for (int i = 0; i < N; ++i) {
        const T* pc = &P(c0, i);
        IMUNAV_UNROLL for (int m = 0; m < M; ++m) B(i, m) = (kAssign ? T(0) : B(i, m)) + pc[m];
      }
    } else {
      T h[M][3];
      IMUNAV_UNROLL for (int m = 0; m < M; ++m)
        IMUNAV_UNROLL for (int k = 0; k < 3; ++k) h[m][k] = H(m, c0 + k);
      for (int i = 0; i < N; ++i) {
        const T* pc = &P(c0, i);
        const T p0 = pc[0], p1 = pc[1], p2 = pc[2];
        IMUNAV_UNROLL for (int m = 0; m < M; ++m)
          B(i, m) = (kAssign ? T(0) : B(i, m)) + (p0 * h[m][0] + p1 * h[m][1] + p2 * h[m][2]);
      }
    }
  };
  bool first = true;
  for (int b = 0; b < kLayoutBlocks; ++b) {
    const std::uint32_t bit = 1u << b;
    if (!(nonzero_blocks & bit)) continue;
    if (first)
      add_block(3 * b, (identity_blocks & bit) != 0, std::true_type{});
    else
      add_block(3 * b, (identity_blocks & bit) != 0, std::false_type{});
    first = false;
  }
  if (first) B.setZero();  // H without nonzero blocks
  for (int b = 0; b < kLayoutBlocks; ++b) {
    if (!(nonzero_blocks & (1u << b))) continue;
    const int c0 = 3 * b;
    IMUNAV_UNROLL for (int m = 0; m < M; ++m)
      IMUNAV_UNROLL for (int l = 0; l < M; ++l)
        S(m, l) += H(m, c0) * B(c0, l) + H(m, c0 + 1) * B(c0 + 1, l) + H(m, c0 + 2) * B(c0 + 2, l);
  }
  out.S = T(0.5) * (S + S.transpose());
  // Cholesky S = L L^T, with 1 / L(m, m).
  Eigen::Matrix<T, M, M> L = Eigen::Matrix<T, M, M>::Zero();
  T inv_diag[M];
  IMUNAV_UNROLL for (int j = 0; j < M; ++j) {
    T d = out.S(j, j);
    IMUNAV_UNROLL for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > T(0))) return out;  // NumericalFailure: S not positive definite (or NaN)
    L(j, j) = std::sqrt(d);
    inv_diag[j] = T(1) / L(j, j);
    IMUNAV_UNROLL for (int i = j + 1; i < M; ++i) {
      T v = out.S(i, j);
      IMUNAV_UNROLL for (int k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
      L(i, j) = v * inv_diag[j];
    }
  }
  if (!r.allFinite()) return out;  // NumericalFailure
  // y <- L^-1 y (forward substitution).
  auto forward = [&](T* y) {
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) {
      T v = y[m];
      IMUNAV_UNROLL for (int k = 0; k < m; ++k) v -= L(m, k) * y[k];
      y[m] = v * inv_diag[m];
    }
  };
  T z[M];
  IMUNAV_UNROLL for (int m = 0; m < M; ++m) z[m] = r(m);
  forward(z);
  T nis = T(0);
  IMUNAV_UNROLL for (int m = 0; m < M; ++m) nis += z[m] * z[m];
  out.nis = nis;
  if (!(out.nis <= gate_nis)) {
    out.status = UpdateStatus::Gated;
    return out;
  }
  if (form == CovarianceUpdate::Joseph) joseph_covariance_update<T, M, N>(P, B, L, inv_diag, out.S);
  // W = B L^-T (row i: L^-1 B(i, :)^T, in place in B), dx = W z.
  Eigen::Matrix<T, N, 1> dx;
  for (int i = 0; i < N; ++i) {
    T* w = &B(i, 0);
    forward(w);
    T d = T(0);
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) d += w[m] * z[m];
    dx(i) = d;
  }
  if (form == CovarianceUpdate::OptimalGain) {
  // P <- P - W W^T: upper triangle two columns at a time, each entry mirrored as it is written.
  int j = 0;
  for (; j + 1 < N; j += 2) {
    T wj[M], wk[M];
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) {
      wj[m] = B(j, m);
      wk[m] = B(j + 1, m);
    }
    for (int i = 0; i <= j; ++i) {
      T a = P(i, j), c = P(i, j + 1);
      IMUNAV_UNROLL for (int m = 0; m < M; ++m) {
        const T bi = B(i, m);
        a -= bi * wj[m];
        c -= bi * wk[m];
      }
      P(i, j) = a;
      P(j, i) = a;
      P(i, j + 1) = c;
      P(j + 1, i) = c;
    }
    T d = P(j + 1, j + 1);
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) d -= wk[m] * wk[m];
    P(j + 1, j + 1) = d;
  }
  for (; j < N; ++j) {
    T wj[M];
    IMUNAV_UNROLL for (int m = 0; m < M; ++m) wj[m] = B(j, m);
    for (int i = 0; i <= j; ++i) {
      T a = P(i, j);
      IMUNAV_UNROLL for (int m = 0; m < M; ++m) a -= B(i, m) * wj[m];
      P(i, j) = a;
      P(j, i) = a;
    }
  }
  }

  inject_error(x, dx);
  // Reset: the new error is taken about the corrected quaternion, P <- G P G^T with
  // G = blockdiag(I - 1/2 [dtheta]x, I): rows and columns theta.
  static_assert(Orientation::err_idx == 0, "theta leads the error state");
  const Mat3<T> G = Mat3<T>::Identity() - T(0.5) * skew<T>(err<Orientation>(dx));
  const Mat3<T> Ptt = P.template topLeftCorner<3, 3>();
  for (int j = 3; j < N; ++j) {
    const T c0 = P(0, j), c1 = P(1, j), c2 = P(2, j);
    IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
      const T v = G(i, 0) * c0 + G(i, 1) * c1 + G(i, 2) * c2;
      P(i, j) = v;
      P(j, i) = v;
    }
  }
  const Mat3<T> Gtt = G * Ptt * G.transpose();
  IMUNAV_UNROLL for (int i = 0; i < 3; ++i)
    IMUNAV_UNROLL for (int j = i; j < 3; ++j) {
      P(i, j) = Gtt(i, j);
      P(j, i) = Gtt(i, j);
    }
  out.status = UpdateStatus::Accepted;
  return out;
}

}  // namespace imunav::fusion
