// Pedestrian step aid (handheld device, walking mode): the velocity in the heading frame of
// the device's forward axis, h = (forward, lateral, vertical) speed, is measured per detected
// step as (step length / step period, 0, 0) (engine/ detects the steps).
//   c      = R_nb e_x                   body forward axis in n
//   psi    = atan2(c_y, c_x)            its heading (about the navigation z axis, NED or ENU)
//   h(x)   = Rz(psi)^T v_n = [ cos psi v_x + sin psi v_y,  -sin psi v_x + cos psi v_y,  v_z ]
//   dh/d dv_n     = Rz(psi)^T
//   dh/d dtheta_b = dh/dpsi dpsi/dc dc/dtheta,  dh/dpsi = (h_y, -h_x, 0),
//                   dpsi/dc = (-c_y, c_x, 0) / (c_x^2 + c_y^2),  dc/dtheta = -R_nb [e_x]x
// Singular when the forward axis is vertical (c_x = c_y = 0): the caller skips the update.
#pragma once

#include "imunav/fusion/measurements/model.hpp"

namespace imunav::fusion {

template <typename T>
Prediction<T, 3> pedestrian_velocity(const NominalVector<T>& x) {
  using namespace State;
  const Mat3<T> R_nb = quat_from_vec<T>(seg<Orientation>(x)).toRotationMatrix();
  const Vec3<T> c = R_nb.col(0);
  const T c2 = c.x() * c.x() + c.y() * c.y();
  const T inv = T(1) / std::sqrt(c2);
  const T cp = c.x() * inv, sp = c.y() * inv;  // cos psi, sin psi
  const Vec3<T> v = seg<Velocity>(x);
  Mat3<T> Rt;
  Rt << cp, sp, T(0), -sp, cp, T(0), T(0), T(0), T(1);
  Prediction<T, 3> out;
  out.h = Rt * v;
  const Vec3<T> dh_dpsi(out.h.y(), -out.h.x(), T(0));
  const Eigen::Matrix<T, 1, 3> dpsi_dc(-c.y() / c2, c.x() / c2, T(0));
  const Mat3<T> dc_dtheta = -R_nb * skew<T>(Vec3<T>::UnitX());
  out.J_z_dx.setZero();
  cols<Orientation>(out.J_z_dx) = dh_dpsi * (dpsi_dc * dc_dtheta);
  cols<Velocity>(out.J_z_dx) = Rt;
  out.nonzero_blocks = block_bit<Orientation>() | block_bit<Velocity>();
  return out;
}

}  // namespace imunav::fusion
