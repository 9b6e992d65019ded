// Rotation helpers on SO(3) / unit quaternions (Hamilton, scalar first).
// References: J. Sola, "Quaternion kinematics for the error-state Kalman filter" (2017),
// eq. (101) Exp map, (105) Log map, (143) right Jacobian; Euler angles are ZYX
// (yaw psi about z, then pitch theta about y, then roll phi about x): R_nb = Rz Ry Rx.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "imunav/fusion/loops.hpp"
#include "imunav/fusion/state.hpp"

namespace imunav::fusion {

template <typename T>
using Quat = Eigen::Quaternion<T>;

template <typename T>
Mat3<T> skew(const Vec3<T>& v) {
  Mat3<T> S;
  S << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return S;
}

// R (c I + [a]x), by columns: column j of R [a]x is R (e_j x ... ) = a combination of two columns
// of R (18 multiply-adds instead of a 3x3 product with the zeros of the skew matrix).
template <typename T>
IMUNAV_INLINE Mat3<T> mul_skew(const Mat3<T>& R, T c, const Vec3<T>& a) {
  Mat3<T> M;
  M.col(0) = c * R.col(0) + a.z() * R.col(1) - a.y() * R.col(2);
  M.col(1) = c * R.col(1) + a.x() * R.col(2) - a.z() * R.col(0);
  M.col(2) = c * R.col(2) + a.y() * R.col(0) - a.x() * R.col(1);
  return M;
}
// R [a]x.
template <typename T>
IMUNAV_INLINE Mat3<T> mul_skew(const Mat3<T>& R, const Vec3<T>& a) {
  Mat3<T> M;
  M.col(0) = a.z() * R.col(1) - a.y() * R.col(2);
  M.col(1) = a.x() * R.col(2) - a.z() * R.col(0);
  M.col(2) = a.y() * R.col(0) - a.x() * R.col(1);
  return M;
}

// Below this squared angle (rad^2) the SO(3) functions use their Taylor series, truncated
// where the first omitted term is under half an ulp of the result: in float up to 0.1 rad^2
// (|angle| < 0.32 rad, every IMU increment), in double up to 1e-4 rad^2. This is both
// cheaper than sin/cos (on a Cortex-M4F by an order of magnitude; docs/performance.md)
// and avoids the cancellation in 1 - cos(a) and a - sin(a) in float.
template <typename T>
constexpr T so3_series_limit() {
  return std::numeric_limits<T>::digits > 24 ? T(1e-4) : T(0.1);
}

// Exp: rotation vector -> unit quaternion, q = [cos(|v|/2), sin(|v|/2) v/|v|] (Sola eq. 101).
template <typename T>
IMUNAV_INLINE Quat<T> quat_exp(const Vec3<T>& v) {
  const T a2 = v.squaredNorm();
  T w, s;
  if (a2 < so3_series_limit<T>()) {
    // cos(a/2) = 1 - a^2/8 + a^4/384 - ...,  sin(a/2)/a = 1/2 - a^2/48 + a^4/3840 - ...
    w = T(1) - a2 * (T(1) / T(8) - a2 * (T(1) / T(384)));
    s = T(0.5) - a2 * (T(1) / T(48) - a2 * (T(1) / T(3840)));
  } else {
    const T a = std::sqrt(a2);
    w = std::cos(a / T(2));
    s = std::sin(a / T(2)) / a;
  }
  return Quat<T>(w, s * v.x(), s * v.y(), s * v.z());
}

// Log: unit quaternion -> rotation vector in (-pi, pi] (Sola eq. 105).
template <typename T>
Vec3<T> quat_log(const Quat<T>& q_in) {
  Quat<T> q = q_in;
  if (q.w() < T(0)) q.coeffs() = -q.coeffs();  // shortest rotation
  const Vec3<T> u = q.vec();
  const T n = u.norm();
  if (n < T(1e-9)) return T(2) * u / q.w();
  return T(2) * std::atan2(n, q.w()) * u / n;
}

// Right Jacobian of SO(3): Exp(v + dv) ~ Exp(v) Exp(Jr(v) dv) (Sola eq. 143), times `scale`:
//   Jr = I - (1 - cos a)/a^2 [v]x + (a - sin a)/a^3 [v]x^2,   [v]x^2 = v v^T - a^2 I.
template <typename T>
IMUNAV_INLINE Mat3<T> right_jacobian(const Vec3<T>& v, T scale = T(1)) {
  const T a2 = v.squaredNorm();
  T c1, c2;
  if (a2 < so3_series_limit<T>()) {
    // (1 - cos a)/a^2 = 1/2 - a^2/24 + a^4/720 - ...,  (a - sin a)/a^3 = 1/6 - a^2/120 + a^4/5040 - ...
    c1 = T(0.5) - a2 * (T(1) / T(24) - a2 * (T(1) / T(720)));
    c2 = T(1) / T(6) - a2 * (T(1) / T(120) - a2 * (T(1) / T(5040)));
  } else {
    const T a = std::sqrt(a2);
    c1 = (T(1) - std::cos(a)) / a2;
    c2 = (a - std::sin(a)) / (a2 * a);
  }
  const Vec3<T> e = (scale * c2) * v, k = (scale * c1) * v;
  const T d = scale * (T(1) - c2 * a2);
  Mat3<T> J;
  J << e.x() * v.x() + d, e.x() * v.y() + k.z(), e.x() * v.z() - k.y(),
       e.y() * v.x() - k.z(), e.y() * v.y() + d, e.y() * v.z() + k.x(),
       e.z() * v.x() + k.y(), e.z() * v.y() - k.x(), e.z() * v.z() + d;
  return J;
}

// 1 / |q| from n2 = |q|^2, for a q that is unit to rounding (a product of unit quaternions): one
// Newton step of 1/sqrt(n2) about n2 = 1, k = 1 - (n2 - 1)/2, leaves |k q| - 1 = O((n2 - 1)^2),
// under rounding while |n2 - 1| < sqrt(eps); otherwise (a quaternion set from outside) the exact
// 1/sqrt(n2). It saves a square root and a division on the serial chain from one attitude to
// the next (propagate_nominal).
template <typename T>
IMUNAV_INLINE T near_unit_inverse_norm(T n2) {
  const T e = n2 - T(1);
  return std::abs(e) < std::sqrt(std::numeric_limits<T>::epsilon()) ? T(1) - T(0.5) * e : T(1) / std::sqrt(n2);
}

// Manifold operations with the body-frame (right) attitude error of conventions.hpp.
template <typename T>
Quat<T> boxplus(const Quat<T>& q, const Vec3<T>& dtheta_b) {
  return (q * quat_exp(dtheta_b)).normalized();
}
template <typename T>
Vec3<T> boxminus(const Quat<T>& q1, const Quat<T>& q0) {
  return quat_log(q0.conjugate() * q1);
}

// Quaternion from / to the nominal vector's (qw,qx,qy,qz) order.
template <typename T, class V>
Quat<T> quat_from_vec(const V& q4) {
  return Quat<T>(q4(0), q4(1), q4(2), q4(3));
}
template <typename T>
Eigen::Matrix<T, 4, 1> vec_from_quat(const Quat<T>& q) {
  return Eigen::Matrix<T, 4, 1>(q.w(), q.x(), q.y(), q.z());
}

// d q / d dtheta_b of q (x) Exp(dtheta_b) at dtheta_b = 0 (4x3, rows qw,qx,qy,qz):
// q (x) [1, dtheta/2] = [w - v.dtheta/2, w dtheta/2 + v + v x dtheta/2].
template <typename T>
Eigen::Matrix<T, 4, 3> quat_error_jacobian(const Quat<T>& q) {
  Eigen::Matrix<T, 4, 3> J;
  const Vec3<T> v = q.vec();
  J.row(0) = -T(0.5) * v.transpose();
  J.template bottomRows<3>() = T(0.5) * (q.w() * Mat3<T>::Identity() + skew(v));
  return J;
}
// Its left inverse (3x4): dtheta_b ~ 2 [-v, w I - [v]x] dq for a unit quaternion.
template <typename T>
Eigen::Matrix<T, 3, 4> quat_error_jacobian_inverse(const Quat<T>& q) {
  Eigen::Matrix<T, 3, 4> J;
  const Vec3<T> v = q.vec();
  J.col(0) = -T(2) * v;
  J.template rightCols<3>() = T(2) * (q.w() * Mat3<T>::Identity() - skew(v));
  return J;
}

// ZYX Euler angles (roll, pitch, yaw) in radians of R_nb.
template <typename T>
Vec3<T> euler_from_quat(const Quat<T>& q) {
  const Mat3<T> R = q.toRotationMatrix();
  const T pitch = std::asin(std::max(T(-1), std::min(T(1), -R(2, 0))));
  return Vec3<T>(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0)));
}
template <typename T>
Quat<T> quat_from_euler(T roll, T pitch, T yaw) {
  using AA = Eigen::AngleAxis<T>;
  return Quat<T>(AA(yaw, Vec3<T>::UnitZ()) * AA(pitch, Vec3<T>::UnitY()) * AA(roll, Vec3<T>::UnitX()));
}
// d(roll,pitch,yaw) / d dtheta_b: the body-rate to Euler-rate matrix (singular at pitch +-90 deg).
template <typename T>
Mat3<T> euler_error_jacobian(T roll, T pitch) {
  const T sr = std::sin(roll), cr = std::cos(roll), cp = std::cos(pitch), tp = std::tan(pitch);
  Mat3<T> W;
  W << T(1), sr * tp, cr * tp, T(0), cr, -sr, T(0), sr / cp, cr / cp;
  return W;
}

}  // namespace imunav::fusion
