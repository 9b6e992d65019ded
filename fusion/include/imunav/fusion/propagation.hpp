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
// The structured kernels are in covariance_kernel_columns.hpp and covariance_kernel_rows.hpp,
// the transition's blocks and the process noise of one sample in transition.hpp.
#pragma once

#include "imunav/fusion/covariance_kernel_columns.hpp"
#include "imunav/fusion/covariance_kernel_rows.hpp"
#include "imunav/fusion/transition.hpp"

namespace imunav::fusion {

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

// P <- F P F^T + Q, using the block structure of F (rows/columns theta, p, v change) and the
// symmetry of P. Two kernels compute the same products in a different order:
//   propagate_covariance_columns: column by column of P, scalars in registers (MCUs, no SIMD);
//   propagate_covariance_rows:    row by row of F_a P as sums of whole rows of P, and the
//                                 leading block and the transposed cross block on Eigen packets
//                                 (SIMD hosts).
// Both are tested against the dense reference above (the row kernel with every packet width
// the build has). The kernel for the target: the row form where Eigen has packets of T (SIMD
// hosts), the column form otherwise (the Cortex-M4F build defines EIGEN_DONT_VECTORIZE).
// P: the 21 x 21 covariance, or the storage of a larger layout whose leading block it is.
template <typename T, int S>
void propagate_covariance(Eigen::Matrix<T, S, S>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  if constexpr (kRowLanes<T> >= 2)
    propagate_covariance_rows(P, F, n, fs);
  else
    propagate_covariance_columns(P, F, n, fs);
}

}  // namespace imunav::fusion
