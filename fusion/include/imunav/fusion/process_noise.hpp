// insfilterMARG process noise parameters and their discrete-time covariance.
//
// Semantics (as insfilterMARG): each parameter is a per-axis variance of one IMU sample at the
// nominal rate fs = IMUSampleRate.
//   GyroscopeNoise          (rad/s)^2   white rate noise;      = N_g^2 fs, N_g in rad/s/sqrt(Hz)
//   AccelerometerNoise      (m/s^2)^2   white accel noise;     = N_a^2 fs, N_a in m/s^2/sqrt(Hz)
//   GyroscopeBiasNoise      (rad/s)^2   rate-bias increment;   = K_g^2 / fs, K_g in rad/s^2/sqrt(Hz)
//   AccelerometerBiasNoise  (m/s^2)^2   accel-bias increment;  = K_a^2 / fs, K_a in m/s^3/sqrt(Hz)
//   GeomagneticVectorNoise  uT^2        additive per sample on m_n
//   MagnetometerBiasNoise   uT^2        additive per sample on b_m
// With a sample interval dt that differs from 1/fs (jitter, dropped samples) the variances are
// scaled so that the underlying densities are preserved:
//   Q_dtheta = GyroscopeNoise dt/fs        (= N_g^2 dt, angle random walk)
//   Q_dvel   = AccelerometerNoise dt/fs    (= N_a^2 dt, velocity random walk; rotated to n)
//   Q_bdtheta = GyroscopeBiasNoise dt/fs   (bias of the increment: (K_g^2 dt) / fs^2)
//   Q_bdvel  = AccelerometerBiasNoise dt/fs
//   Q_m      = GeomagneticVectorNoise dt fs,  Q_bm = MagnetometerBiasNoise dt fs
// which are exactly insfilterMARG's per-sample values when dt = 1/fs.
#pragma once

#include "imunav/fusion/state.hpp"

namespace imunav::fusion {

template <typename T>
struct ProcessNoise {
  Vec3<T> gyroscope_noise = Vec3<T>::Constant(T(1e-9));           // insfilterMARG defaults
  Vec3<T> accelerometer_noise = Vec3<T>::Constant(T(1e-4));
  Vec3<T> gyroscope_bias_noise = Vec3<T>::Constant(T(1e-10));
  Vec3<T> accelerometer_bias_noise = Vec3<T>::Constant(T(1e-4));
  Vec3<T> geomagnetic_vector_noise = Vec3<T>::Constant(T(1e-6));
  Vec3<T> magnetometer_bias_noise = Vec3<T>::Constant(T(0.1));
};

// The random walks of the optional scale-factor states (layout ScaleFactors,
// scale_factor_propagation.hpp): dimensionless variance added per nominal sample, as the
// magnetometer's (Q_k = noise dt fs). 1e-12 per sample at 100 Hz is a walk of about 0.06 % in an hour.
template <typename T>
struct ScaleFactorNoise {
  Vec3<T> gyroscope_scale_noise = Vec3<T>::Constant(T(1e-12));
  Vec3<T> accelerometer_scale_noise = Vec3<T>::Constant(T(1e-12));
};

// Gravity in the tangent-plane navigation frame, linear in position:
//   g_n(p_n) = g0_n + diag(gradient) p_n
// g0_n is normal gravity at the reference ((0,0,g) in NED); the gradient tilts it towards the
// earth's centre away from the reference (-g/(M+h), -g/(N+h)) and adds the free-air gradient
// (+2g/R) downwards (values from earth/earth.hpp tangent_gravity()).
template <typename T>
struct Gravity {
  Vec3<T> g0_n = Vec3<T>(T(0), T(0), T(9.80665));
  Vec3<T> gradient = Vec3<T>::Zero();  // 1/s^2

  Vec3<T> at(const Vec3<T>& p_n) const { return g0_n + gradient.cwiseProduct(p_n); }
};

}  // namespace imunav::fusion
