// The C API's configuration (imunav_online.h) as an online::Config in any scalar: the one
// conversion that the C API (float) and the host's runs (engine/online_run.hpp, double or
// float) share, so that a firmware and a host run of the same configuration agree.
#pragma once

#include "imunav/online/engine.hpp"
#include "imunav/online/imunav_online.h"

namespace imunav::online {

namespace c_config_detail {
template <typename T>
fusion::Vec3<T> vec(const float* v) {
  return fusion::Vec3<T>(T(v[0]), T(v[1]), T(v[2]));
}
template <typename T>
fusion::Mat3<T> mat(const float* m) {
  fusion::Mat3<T> R;
  R << T(m[0]), T(m[1]), T(m[2]), T(m[3]), T(m[4]), T(m[5]), T(m[6]), T(m[7]), T(m[8]);
  return R;
}
template <typename T>
void put(const fusion::Vec3<T>& v, float* out) {
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(v(i));
}
template <typename T>
void put(const fusion::Mat3<T>& R, float* out) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = static_cast<float>(R(i, j));
}
}  // namespace c_config_detail

template <typename T>
Config<T> config_from_c(const imunav_online_config& c) {
  using namespace c_config_detail;
  Config<T> k;
  k.imu_rate_hz = T(c.imu_rate_hz);
  k.noise.gyroscope_noise = vec<T>(c.gyroscope_noise);
  k.noise.accelerometer_noise = vec<T>(c.accelerometer_noise);
  k.noise.gyroscope_bias_noise = vec<T>(c.gyroscope_bias_noise);
  k.noise.accelerometer_bias_noise = vec<T>(c.accelerometer_bias_noise);
  k.noise.geomagnetic_vector_noise = vec<T>(c.geomagnetic_vector_noise);
  k.noise.magnetometer_bias_noise = vec<T>(c.magnetometer_bias_noise);
  k.R_bs = mat<T>(c.R_bs);
  k.R_bs_mag = mat<T>(c.R_bs_mag);
  k.lever_arm_b = vec<T>(c.lever_arm_b);
  k.horizon_s = T(c.horizon_s);
  k.level_window_s = T(c.level_window_s);
  k.heading_source = static_cast<HeadingSource>(c.heading_source);
  k.field_n_uT = vec<T>(c.field_n_uT);
  k.use_gnss_velocity = c.use_gnss_velocity != 0;
  k.use_mag = c.use_mag != 0;
  k.zupt = c.zupt != 0;
  k.vehicle = c.vehicle != 0;
  k.walking = c.walking != 0;
  k.default_h_acc_m = T(c.default_h_acc_m);
  k.default_v_acc_m = T(c.default_v_acc_m);
  k.default_s_acc_m_s = T(c.default_s_acc_m_s);
  k.position_noise_scale = T(c.position_noise_scale);
  k.velocity_noise_scale = T(c.velocity_noise_scale);
  k.mag_noise_uT = T(c.mag_noise_uT);
  k.C_vb = mat<T>(c.C_vb);
  return k;
}

// The defaults of Config as the C struct.
inline imunav_online_config default_c_config() {
  using namespace c_config_detail;
  const Config<float> k;
  imunav_online_config c{};
  c.imu_rate_hz = k.imu_rate_hz;
  put(k.noise.gyroscope_noise, c.gyroscope_noise);
  put(k.noise.accelerometer_noise, c.accelerometer_noise);
  put(k.noise.gyroscope_bias_noise, c.gyroscope_bias_noise);
  put(k.noise.accelerometer_bias_noise, c.accelerometer_bias_noise);
  put(k.noise.geomagnetic_vector_noise, c.geomagnetic_vector_noise);
  put(k.noise.magnetometer_bias_noise, c.magnetometer_bias_noise);
  put(k.R_bs, c.R_bs);
  put(k.R_bs_mag, c.R_bs_mag);
  put(k.lever_arm_b, c.lever_arm_b);
  c.horizon_s = k.horizon_s;
  c.level_window_s = k.level_window_s;
  c.heading_source = static_cast<int32_t>(k.heading_source);
  put(k.field_n_uT, c.field_n_uT);
  c.use_gnss_velocity = k.use_gnss_velocity;
  c.use_mag = k.use_mag;
  c.zupt = k.zupt;
  c.vehicle = k.vehicle;
  c.walking = k.walking;
  c.default_h_acc_m = k.default_h_acc_m;
  c.default_v_acc_m = k.default_v_acc_m;
  c.default_s_acc_m_s = k.default_s_acc_m_s;
  c.position_noise_scale = k.position_noise_scale;
  c.velocity_noise_scale = k.velocity_noise_scale;
  c.mag_noise_uT = k.mag_noise_uT;
  put(k.C_vb, c.C_vb);
  return c;
}

}  // namespace imunav::online
