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
// The covariance is propagated through these blocks (a small fraction of the multiply-adds of a
// dense 21x21 F P F^T); propagate_covariance_dense() is the reference it must equal.
#pragma once

#include <type_traits>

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
  // u, v' and q (x) dq are written out by components: as Eigen expressions GCC kept u and the
  // quaternion product in memory as scalars or pairs and read them back with wider loads (two
  // store-forwarding stalls on the host; docs/performance.md).
  const Vec3<T> u(dvel(0) + T(0.5) * (dtheta(1) * dvel(2) - dtheta(2) * dvel(1)),
                  dvel(1) + T(0.5) * (dtheta(2) * dvel(0) - dtheta(0) * dvel(2)),
                  dvel(2) + T(0.5) * (dtheta(0) * dvel(1) - dtheta(1) * dvel(0)));

  const Vec3<T> p = seg<State::Position>(x);
  const Vec3<T> v = seg<State::Velocity>(x);
  const Vec3<T> g = gravity.at(p);
  const Mat3<T>& R = F.R_nb;
  const Vec3<T> v1(v(0) + R(0, 0) * u(0) + R(0, 1) * u(1) + R(0, 2) * u(2) + g(0) * dt,
                   v(1) + R(1, 0) * u(0) + R(1, 1) * u(1) + R(1, 2) * u(2) + g(1) * dt,
                   v(2) + R(2, 0) * u(0) + R(2, 1) * u(1) + R(2, 2) * u(2) + g(2) * dt);
  seg<State::Position>(x) = p + T(0.5) * dt * (v + v1);
  seg<State::Velocity>(x) = v1;
  const Quat<T> dq = quat_exp(dtheta);
  // q' = q (x) dq (Hamilton product), normalised by near_unit_inverse_norm().
  const T qw = q.w() * dq.w() - q.x() * dq.x() - q.y() * dq.y() - q.z() * dq.z();
  const T qx = q.w() * dq.x() + q.x() * dq.w() + q.y() * dq.z() - q.z() * dq.y();
  const T qy = q.w() * dq.y() - q.x() * dq.z() + q.y() * dq.w() + q.z() * dq.x();
  const T qz = q.w() * dq.z() + q.x() * dq.y() - q.y() * dq.x() + q.z() * dq.w();
  const T k = near_unit_inverse_norm(qw * qw + qx * qx + qy * qy + qz * qz);
  x(S::idx) = k * qw;
  x(S::idx + 1) = k * qx;
  x(S::idx + 2) = k * qy;
  x(S::idx + 3) = k * qz;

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

// The discrete process noise of one sample on the navigation blocks (semantics in
// process_noise.hpp): a diagonal on theta, and on v the accelerometer noise rotated to the
// navigation frame, R_nb diag(Q_dvel) R_nb^T, one sum per pair (i <= j) written to both
// triangles, so that P stays exactly symmetric whatever the compiler contracts into fused
// multiply-adds. Written out by elements and inlined (as a call with an Eigen product it cost
// the host predict measurably more).
template <typename T>
struct NavigationNoise {
  Vec3<T> theta;
  Mat3<T> v;
};
template <typename T>
IMUNAV_INLINE NavigationNoise<T> navigation_noise(const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  const T k = F.dt / fs;  // multiplicative noises: variance * dt / fs
  NavigationNoise<T> q;
  q.theta = k * n.gyroscope_noise;
  const Vec3<T> a = k * n.accelerometer_noise;
  const Mat3<T>& R = F.R_nb;
  IMUNAV_UNROLL for (int i = 0; i < 3; ++i)
    IMUNAV_UNROLL for (int j = i; j < 3; ++j)
      q.v(i, j) = q.v(j, i) = R(i, 0) * a(0) * R(j, 0) + R(i, 1) * a(1) * R(j, 1) + R(i, 2) * a(2) * R(j, 2);
  return q;
}

// Adds the process noise of the bias and field blocks (diagonal; no kernel changes them).
template <typename T>
void add_bias_process_noise(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  const T k = F.dt / fs;  // multiplicative noises: variance * dt / fs
  const T a = F.dt * fs;  // additive noises: variance per nominal sample
  cov<DeltaAngleBias, DeltaAngleBias>(P).diagonal() += k * n.gyroscope_bias_noise;
  cov<DeltaVelocityBias, DeltaVelocityBias>(P).diagonal() += k * n.accelerometer_bias_noise;
  cov<GeomagneticField, GeomagneticField>(P).diagonal() += a * n.geomagnetic_vector_noise;
  cov<MagnetometerBias, MagnetometerBias>(P).diagonal() += a * n.magnetometer_bias_noise;
}

// Adds the discrete process noise of one sample.
template <typename T>
void add_process_noise(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  const NavigationNoise<T> q = navigation_noise(F, n, fs);
  cov<Orientation, Orientation>(P).diagonal() += q.theta;
  IMUNAV_UNROLL for (int i = 0; i < 3; ++i)
    IMUNAV_UNROLL for (int j = i; j < 3; ++j) {
      const T p = P(Velocity::err_idx + i, Velocity::err_idx + j) + q.v(i, j);
      P(Velocity::err_idx + i, Velocity::err_idx + j) = p;
      P(Velocity::err_idx + j, Velocity::err_idx + i) = p;
    }
  add_bias_process_noise(P, F, n, fs);
}

// Rows theta_i and v_i of F (the rows that differ from the identity, with p_i = e(p_i) +
// h (e(v_i) + row v_i)) times a vector x over the leading 15 error states: the sums every
// kernel forms, in one order.
//   theta_i: A(i,:) on theta, Th_bth(i,:) on b_dtheta
//   v_i:     e(v_i) + V_p(i) e(p_i) + V_th(i,:) on theta + V_bth(i,:) on b_dtheta + V_bv(i,:) on b_dvel
template <typename T>
inline T transition_row_theta(const Transition<T>& F, int i, const T* x) {
  constexpr int th = State::Orientation::err_idx, bth = State::DeltaAngleBias::err_idx;
  return F.A(i, 0) * x[th] + F.A(i, 1) * x[th + 1] + F.A(i, 2) * x[th + 2] + F.Th_bth(i, 0) * x[bth] +
         F.Th_bth(i, 1) * x[bth + 1] + F.Th_bth(i, 2) * x[bth + 2];
}
template <typename T>
inline T transition_row_v(const Transition<T>& F, int i, const T* x) {
  constexpr int th = State::Orientation::err_idx, pp = State::Position::err_idx, vv = State::Velocity::err_idx,
                bth = State::DeltaAngleBias::err_idx, bv = State::DeltaVelocityBias::err_idx;
  return x[vv + i] + F.V_p(i) * x[pp + i] + F.V_th(i, 0) * x[th] + F.V_th(i, 1) * x[th + 1] +
         F.V_th(i, 2) * x[th + 2] + F.V_bth(i, 0) * x[bth] + F.V_bth(i, 1) * x[bth + 1] +
         F.V_bth(i, 2) * x[bth + 2] + F.V_bv(i, 0) * x[bv] + F.V_bv(i, 1) * x[bv + 1] + F.V_bv(i, 2) * x[bv + 2];
}

// P <- F P F^T + Q, using the block structure of F (rows/columns theta, p, v change) and the
// symmetry of P. Two kernels compute the same products in a different order:
//   propagate_covariance_columns: column by column of P, scalars in registers (MCUs, no SIMD);
//   propagate_covariance_rows:    row by row of F_a P as sums of whole rows of P, and the
//                                 leading block and the transposed cross block on Eigen packets
//                                 (SIMD hosts).
// propagate_covariance() picks the one for the target; both are tested against the dense
// reference (the row kernel with every packet width the build has). Column form, with
// a = (theta, p, v) and F_a the rows of F for a:
//   X = F_a P (9 x 21), computed column by column from the columns of P (= its rows);
//   P'_ab = X_b for the 12 bias/field columns b (and P'_ba its transpose);
//   P'_aa = X F_a^T, only its upper triangle (lower one mirrored: P' is exactly symmetric).
// Written as plain loops over scalars so that the 3x3 blocks of F stay in registers (on a
// Cortex-M4F much faster than the Eigen expressions; docs/performance.md).
template <typename T>
void propagate_covariance_columns(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  constexpr int N = kErrorDim;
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

// The SIMD packet of the row form: the widest packet of T with at most MaxLanes lanes (8: the
// rows theta, p, v of X^T are handled as 8 rows plus one) and at most 32 bytes. 512-bit packets
// measured no faster on an AVX-512 host (AMD Zen 5), and GCC 12 warns falsely
// inside its 512-bit unpack intrinsics. kRowLanes<T> < 2: no packets (the column kernel is used).
// Packet types as template arguments: GCC warns that their alignment attribute is not part of
// the type, which does not matter here (they are only ever named, never stored by type).
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif
namespace detail {
template <typename Packet, int MaxLanes>
struct RowPacketOf {
  using Half = typename Eigen::internal::unpacket_traits<Packet>::half;
  static constexpr bool kNarrow = Eigen::internal::unpacket_traits<Packet>::size <= MaxLanes && sizeof(Packet) <= 32;
  static constexpr bool kSmallest = std::is_same<Half, Packet>::value;
  using type = typename std::conditional_t<kNarrow || kSmallest, std::common_type<Packet>, RowPacketOf<Half, MaxLanes>>::type;
};
}  // namespace detail
template <typename T, int MaxLanes = 8>
using RowPacket = typename detail::RowPacketOf<typename Eigen::internal::packet_traits<T>::type, MaxLanes>::type;
template <typename T, int MaxLanes = 8>
constexpr int kRowLanes = Eigen::internal::unpacket_traits<RowPacket<T, MaxLanes>>::size;

// Row form of the same product, for SIMD hosts. Row r of X = F_a P is sum_k F(r,k) P(k,:), and
// P(k,:) is the contiguous column k of the symmetric P: every row of X is a few AXPYs over
// contiguous elements (most of the multiply-adds; the compiler vectorises them).
// What is left is mostly moving data, on Eigen packets of L = 2, 4 or 8 lanes (Pk):
//   rows 8..20 of columns 0..8 of P' are the rows of X (contiguous copies);
//   rows 0..7 of columns 9..20 are its columns, from L x L transposes of X (ptranspose);
//   the same transposed rows of X^T build P'_aa = F_a X^T by columns over the rows 0..7 (the
//   upper triangle is used: the lower one is its transpose, so P' is exactly symmetric);
//   row and column 8 (v_z) are scalars.
// The process noise of theta and v is added to the upper triangle before it is written. On an
// AVX-512 host (AMD Zen 5) this is faster than the previous form, whose transposed cross
// block was written by scalar stores (docs/performance.md).
template <typename T, int Lanes = kRowLanes<T>>
void propagate_covariance_rows(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  using Eigen::internal::padd;
  using Eigen::internal::pblend;
  using Eigen::internal::pload;
  using Eigen::internal::pmadd;
  using Eigen::internal::pmul;
  using Eigen::internal::pset1;
  using Eigen::internal::pstore;
  using Eigen::internal::pstoreu;
  using Pk = RowPacket<T, Lanes>;
  constexpr int L = Eigen::internal::unpacket_traits<Pk>::size;
  static_assert(L == Lanes && 8 % L == 0 && L >= 2, "the row kernel needs packets of 2, 4 or 8 lanes");
  constexpr int N = kErrorDim;
  constexpr int kTop = Velocity::err_idx + Velocity::err_dim;
  static_assert(Orientation::err_idx == 0 && Position::err_idx == 3 && Velocity::err_idx == 6 &&
                    DeltaAngleBias::err_idx == 9 && DeltaVelocityBias::err_idx == 12,
                "the structured propagation assumes theta, p, v, b_dtheta, b_dvel lead the error state");
  constexpr int th = 0, pp = 3, vv = 6, bth = 9, bv = 12;
  constexpr int kLead = bv + 3;            // the columns F_a has
  constexpr int kStride = (N + 7) / 8 * 8;  // rows of X padded to whole packets
  constexpr int kRows = 8;                  // rows of X^T handled as packets (theta, p, v_x, v_y)
  const T h = T(0.5) * F.dt;

  // X = F_a P by rows, over kStride columns: the last three read the next column of P (k < 15,
  // so inside P) and are never stored.
  alignas(64) T X[kTop][kStride];
  const T* row[kLead];  // row[k][j] = P(k, j) = P(j, k)
  for (int k = 0; k < kLead; ++k) row[k] = &P(0, k);
  for (int i = 0; i < 3; ++i) {
    const T a0 = F.A(i, 0), a1 = F.A(i, 1), a2 = F.A(i, 2);
    const T b0 = F.Th_bth(i, 0), b1 = F.Th_bth(i, 1), b2 = F.Th_bth(i, 2);
    T* x_th = X[th + i];
    for (int j = 0; j < kStride; ++j)
      x_th[j] = a0 * row[th][j] + a1 * row[th + 1][j] + a2 * row[th + 2][j] + b0 * row[bth][j] +
                b1 * row[bth + 1][j] + b2 * row[bth + 2][j];
    const T d = F.V_p(i), t0 = F.V_th(i, 0), t1 = F.V_th(i, 1), t2 = F.V_th(i, 2);
    const T e0 = F.V_bth(i, 0), e1 = F.V_bth(i, 1), e2 = F.V_bth(i, 2);
    const T g0 = F.V_bv(i, 0), g1 = F.V_bv(i, 1), g2 = F.V_bv(i, 2);
    const T* r_v = row[vv + i];
    const T* r_p = row[pp + i];
    T* x_v = X[vv + i];
    T* x_p = X[pp + i];
    for (int j = 0; j < kStride; ++j) {
      const T v = r_v[j] + d * r_p[j] + t0 * row[th][j] + t1 * row[th + 1][j] + t2 * row[th + 2][j] +
                  e0 * row[bth][j] + e1 * row[bth + 1][j] + e2 * row[bth + 2][j] + g0 * row[bv][j] +
                  g1 * row[bv + 1][j] + g2 * row[bv + 2][j];
      x_v[j] = v;
      x_p[j] = r_p[j] + h * (r_v[j] + v);
    }
  }

  // P'_aa by columns (YC[s][r] = P'(r, s), rows 0..7 as packets) from X^T = P F_a^T:
  // column s of P'_aa is sum_k F_a(s, k) X^T(k, :), and row k of X^T comes from the L x L
  // transposes of rows 0..7 of X, one row block at a time; each transposed row k >= 9 is also
  // rows 0..7 of column k of P' (the cross block above the diagonal). Column k of F_a is sparse:
  //   theta_c: A(:,c) on theta rows, V_th(:,c) on v rows (and h V_th(:,c) on p rows, via v)
  //   p_i:     1 on p_i (and h V_p(i)), V_p(i) on v_i
  //   v_i:     1 on v_i, dt = h + h on p_i (h directly, h via v_i)
  //   b_dtheta_c: Th_bth(:,c) on theta, V_bth(:,c) on v;   b_dvel_c: V_bv(:,c) on v
  // so the p rows are p_i = (X^T(p_i) + h X^T(v_i)) + h v_i. The process noise of theta and v
  // is added to the upper triangle as multiples of unit packets.
  constexpr int NB = kRows / L;  // row blocks
  alignas(64) static constexpr T kUnit[kRows][kRows] = {{1, 0, 0, 0, 0, 0, 0, 0}, {0, 1, 0, 0, 0, 0, 0, 0},
                                                      {0, 0, 1, 0, 0, 0, 0, 0}, {0, 0, 0, 1, 0, 0, 0, 0},
                                                      {0, 0, 0, 0, 1, 0, 0, 0}, {0, 0, 0, 0, 0, 1, 0, 0},
                                                      {0, 0, 0, 0, 0, 0, 1, 0}, {0, 0, 0, 0, 0, 0, 0, 1}};
  const NavigationNoise<T> q = navigation_noise(F, n, fs);
  const Pk hh = pset1<Pk>(h);
  alignas(64) T YC[kTop][kRows];
  for (int b = 0; b < NB; ++b) {
    const int r0 = b * L;
    Pk y_th[3], y_v[3], y_p[3];
    IMUNAV_UNROLL for (int k0 = 0; k0 < kStride; k0 += L) {
      Eigen::internal::PacketBlock<Pk, L> blk;
      for (int m = 0; m < L; ++m) blk.packet[m] = pload<Pk>(&X[r0 + m][k0]);
      Eigen::internal::ptranspose(blk);
      IMUNAV_UNROLL for (int m = 0; m < L; ++m) {
        const int k = k0 + m;
        const Pk x = blk.packet[m];  // X^T(k, r0 .. r0 + L - 1)
        if (k >= kTop && k < N) pstoreu(&P(r0, k), x);
        if (k < th + 3) {
          const int c = k - th;
          IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
            y_th[i] = c == 0 ? pmul(pset1<Pk>(F.A(i, c)), x) : pmadd(pset1<Pk>(F.A(i, c)), x, y_th[i]);
            y_v[i] = c == 0 ? pmul(pset1<Pk>(F.V_th(i, c)), x) : pmadd(pset1<Pk>(F.V_th(i, c)), x, y_v[i]);
          }
        } else if (k < pp + 3) {
          const int i = k - pp;
          y_v[i] = pmadd(pset1<Pk>(F.V_p(i)), x, y_v[i]);
          y_p[i] = x;
        } else if (k < vv + 3) {
          const int i = k - vv;
          y_v[i] = padd(x, y_v[i]);
          y_p[i] = pmadd(hh, x, y_p[i]);
        } else if (k < bth + 3) {
          const int c = k - bth;
          IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
            y_th[i] = pmadd(pset1<Pk>(F.Th_bth(i, c)), x, y_th[i]);
            y_v[i] = pmadd(pset1<Pk>(F.V_bth(i, c)), x, y_v[i]);
          }
        } else if (k < bv + 3) {
          const int c = k - bv;
          IMUNAV_UNROLL for (int i = 0; i < 3; ++i) y_v[i] = pmadd(pset1<Pk>(F.V_bv(i, c)), x, y_v[i]);
        }
      }
    }
    IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
      y_p[i] = pmadd(hh, y_v[i], y_p[i]);
      if ((th + i) / L == b) y_th[i] = pmadd(pset1<Pk>(q.theta(i)), pload<Pk>(&kUnit[th + i][r0]), y_th[i]);
      IMUNAV_UNROLL for (int j = 0; j <= i; ++j) {
        if (vv + j < kRows && (vv + j) / L == b)
          y_v[i] = pmadd(pset1<Pk>(q.v(j, i)), pload<Pk>(&kUnit[vv + j][r0]), y_v[i]);
      }
      pstore(&YC[th + i][r0], y_th[i]);
      pstore(&YC[pp + i][r0], y_p[i]);
      pstore(&YC[vv + i][r0], y_v[i]);
    }
  }
  // P'(8, 8) with its noise: row 8 of X^T is row 8 of X.
  constexpr int kLast = kTop - 1;
  const T p88 = transition_row_v(F, 2, X[kLast]) + q.v(2, 2);

  // Rows 8..20 of columns 0..8 from the rows of X, loaded at the alignment they were stored
  // with (a load that straddles two earlier stores cannot be forwarded from them); row 8 is
  // overwritten by the leading block below.
  for (int c = 0; c < kTop; ++c) {
    T* col = &P(0, c);
    for (int j0 = kRows; j0 + L <= N; j0 += L) pstoreu(col + j0, pload<Pk>(&X[c][j0]));
    for (int j = (N - kRows) / L * L + kRows; j < N; ++j) col[j] = X[c][j];
  }
  // The leading 8 x 8 block: the upper triangle of YC and below it its transpose YT (blocks at
  // or below the diagonal only).
  alignas(64) T YT[kRows][kRows];  // YT[c][r] = YC[r][c]
  for (int c0 = 0; c0 < kRows; c0 += L)
    for (int r0 = c0; r0 < kRows; r0 += L) {
      Eigen::internal::PacketBlock<Pk, L> blk;
      for (int i = 0; i < L; ++i) blk.packet[i] = pload<Pk>(&YC[r0 + i][c0]);
      Eigen::internal::ptranspose(blk);
      for (int i = 0; i < L; ++i) pstore(&YT[c0 + i][r0], blk.packet[i]);
    }
  for (int c = 0; c < kRows; ++c) {
    T* col = &P(0, c);
    for (int r0 = 0; r0 < kRows; r0 += L) {
      if (r0 + L - 1 <= c) {
        pstoreu(col + r0, pload<Pk>(&YC[c][r0]));
      } else if (r0 > c) {
        pstoreu(col + r0, pload<Pk>(&YT[c][r0]));
      } else {
        Eigen::internal::Selector<L> upper;
        for (int m = 0; m < L; ++m) upper.select[m] = r0 + m <= c;
        pstoreu(col + r0, pblend(upper, pload<Pk>(&YC[c][r0]), pload<Pk>(&YT[c][r0])));
      }
    }
    col[kLast] = YC[kLast][c];
  }
  T* col8 = &P(0, kLast);
  for (int r0 = 0; r0 < kRows; r0 += L) pstoreu(col8 + r0, pload<Pk>(&YC[kLast][r0]));
  col8[kLast] = p88;
  for (int j = kTop; j < N; ++j) P(kLast, j) = X[kLast][j];
  add_bias_process_noise(P, F, n, fs);
}
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

// The kernel for the target: the row form where Eigen has packets of T (SIMD hosts), the
// column form otherwise (the Cortex-M4F build defines EIGEN_DONT_VECTORIZE).
template <typename T>
void propagate_covariance(ErrorCovariance<T>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  if constexpr (kRowLanes<T> >= 2)
    propagate_covariance_rows(P, F, n, fs);
  else
    propagate_covariance_columns(P, F, n, fs);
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
