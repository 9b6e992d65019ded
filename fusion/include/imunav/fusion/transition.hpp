// The error-state transition of one IMU sample (its non-identity blocks, propagation.hpp has
// the model), the rows every covariance kernel forms from it, and the process noise of one
// sample: what the dense reference (propagation.hpp) and the structured kernels
// (covariance_kernel_columns.hpp, covariance_kernel_rows.hpp) share.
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
template <typename T, int S>
void add_bias_process_noise(Eigen::Matrix<T, S, S>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  const T k = F.dt / fs;  // multiplicative noises: variance * dt / fs
  const T a = F.dt * fs;  // additive noises: variance per nominal sample
  cov<DeltaAngleBias, DeltaAngleBias>(P).diagonal() += k * n.gyroscope_bias_noise;
  cov<DeltaVelocityBias, DeltaVelocityBias>(P).diagonal() += k * n.accelerometer_bias_noise;
  cov<GeomagneticField, GeomagneticField>(P).diagonal() += a * n.geomagnetic_vector_noise;
  cov<MagnetometerBias, MagnetometerBias>(P).diagonal() += a * n.magnetometer_bias_noise;
}

// Adds the discrete process noise of one sample.
template <typename T, int S>
void add_process_noise(Eigen::Matrix<T, S, S>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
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

}  // namespace imunav::fusion
