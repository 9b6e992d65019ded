// Zero-velocity update (ZUPT): while the device is still, its velocity is zero.
//   h(x) = v_n                        (the IMU's velocity; measured z = 0)
//   dh/d dv_n = I
// The still detector that decides when to apply it lives outside the core (engine/).
#pragma once

#include "imunav/fusion/measurements/model.hpp"

namespace imunav::fusion {

template <typename T>
Prediction<T, 3> zero_velocity(const NominalVector<T>& x) {
  using namespace State;
  Prediction<T, 3> out;
  out.h = seg<Velocity>(x);
  out.J_z_dx.setZero();
  cols<Velocity>(out.J_z_dx).setIdentity();
  out.nonzero_blocks = block_bit<Velocity>();
  out.identity_blocks = block_bit<Velocity>();
  return out;
}

}  // namespace imunav::fusion
