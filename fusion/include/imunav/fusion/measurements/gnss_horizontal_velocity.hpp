// GNSS antenna velocity, north and east only: receivers that give speed and course over ground
// but no vertical rate (NMEA RMC / VTG, phones). The first two rows of gnss_velocity.hpp:
//   h(x) = P_h (v_n + R_nb (w_b x l_b)),    P_h = [I_2 0]
//   dh/d dx = P_h (dh_3/d dx)               (each block is the top two rows of gnss_velocity's)
#pragma once

#include "imunav/fusion/measurements/gnss_velocity.hpp"

namespace imunav::fusion {

template <typename T>
Prediction<T, 2> gnss_horizontal_velocity(const NominalVector<T>& x, const Vec3<T>& l_b, const Vec3<T>& w_meas_b,
                                          T fs) {
  const Prediction<T, 3> v = gnss_velocity(x, l_b, w_meas_b, fs);
  Prediction<T, 2> out;
  out.h = v.h.template head<2>();
  out.J_z_dx = v.J_z_dx.template topRows<2>();
  out.nonzero_blocks = v.nonzero_blocks;
  out.identity_blocks = 0;  // the velocity block is [I_2 0], not an identity
  return out;
}

}  // namespace imunav::fusion
