// Non-holonomic constraint (NHC) of a land vehicle: a wheel on the ground neither slips
// sideways nor leaves the road, so the velocity in the vehicle frame v (x forward, y right,
// z down) has no lateral and no vertical component (measured z = 0).
//   v_v  = C_vb R_nb^T v_n            C_vb: IMU mounting rotation (body b to vehicle v)
//   h(x) = [v_v.y, v_v.z]
//   dh/d dtheta_b = S C_vb [R_nb^T v_n]x      (Exp(-dtheta) R^T v ~ R^T v - dtheta x R^T v)
//   dh/d dv_n     = S C_vb R_nb^T             S = rows y, z
// The lever arm between the IMU and the rear axle (omega x l) is neglected.
#pragma once

#include "imunav/fusion/measurements/model.hpp"

namespace imunav::fusion {

template <typename T>
Prediction<T, 2> nonholonomic(const NominalVector<T>& x, const Mat3<T>& C_vb) {
  using namespace State;
  const Mat3<T> R_bn = quat_from_vec<T>(seg<Orientation>(x)).toRotationMatrix().transpose();
  const Vec3<T> v_b = R_bn * seg<Velocity>(x);
  const Eigen::Matrix<T, 2, 3> SC = C_vb.template bottomRows<2>();
  Prediction<T, 2> out;
  out.h = SC * v_b;
  out.J_z_dx.setZero();
  cols<Orientation>(out.J_z_dx) = SC * skew<T>(v_b);
  cols<Velocity>(out.J_z_dx) = SC * R_bn;
  out.nonzero_blocks = block_bit<Orientation>() | block_bit<Velocity>();
  return out;
}

}  // namespace imunav::fusion
