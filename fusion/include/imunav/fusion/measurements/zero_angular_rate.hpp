// Zero-angular-rate update (ZARU): while the device is still, the true rate is zero (the
// earth's rotation is neglected, conventions.hpp), so the measured delta angle of one sample
// at the nominal rate, z = w_meas / fs (averaged over the still window), is the delta-angle bias.
//   h(x) = b_dtheta
//   dh/d db_dtheta = I
#pragma once

#include "imunav/fusion/measurements/model.hpp"

namespace imunav::fusion {

template <typename T>
Prediction<T, 3> zero_angular_rate(const NominalVector<T>& x) {
  using namespace State;
  Prediction<T, 3> out;
  out.h = seg<DeltaAngleBias>(x);
  out.J_z_dx.setZero();
  cols<DeltaAngleBias>(out.J_z_dx).setIdentity();
  out.nonzero_blocks = block_bit<DeltaAngleBias>();
  out.identity_blocks = block_bit<DeltaAngleBias>();
  return out;
}

}  // namespace imunav::fusion
