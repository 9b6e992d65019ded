// The forward filter configuration that matches a simulated scenario's sensors: process noises
// from sim::matching_process_noise() of its IMU, bias priors from its turn-on biases, the
// sample rate of the scenario. Shared by the system tests that fuse simulated data.
//
// init.course_min_speed_m_s 0.1 instead of the default: with 0.5 the fixes of the first second
// of a smooth start (0.2 m/s) are fused while the yaw is unknown (sigma pi), which rotates the
// free-yaw frame under the in-motion alignment: it then ends 50+ deg off even with a perfect
// IMU (an engine issue, reported; not a simulator one).
#pragma once

#include <algorithm>
#include <cmath>

#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace imunav::test {

// The default configuration without the platform detection: the filter without an aid unless a
// test asks for one (tests/system/platform.cpp covers the detection).
inline imunav::Config plain_config() {
  imunav::Config c = io::default_config();
  c.platform.detect = false;
  return c;
}

inline imunav::Config matching_config(const sim::Scenario& sc) {
  imunav::Config c = io::default_config();
  c.smoother.enabled = false;
  c.init.course_min_speed_m_s = 0.1;
  c.imu_sample_rate_hz = sc.imu.rate_hz;
  const fusion::ProcessNoise<double> q = sim::matching_process_noise(sc.imu);
  c.process_noise.gyroscope_noise = q.gyroscope_noise;
  c.process_noise.accelerometer_noise = q.accelerometer_noise;
  c.process_noise.gyroscope_bias_noise = q.gyroscope_bias_noise;
  c.process_noise.accelerometer_bias_noise = q.accelerometer_bias_noise;
  c.init.sigma_gyro_bias_deg_s = std::max(0.05, 3 * sc.imu.gyro.turn_on_bias.maxCoeff() * 180 / M_PI);
  c.init.sigma_accel_bias_m_s2 = std::max(0.02, 3 * sc.imu.accel.turn_on_bias.maxCoeff());
  // The filter without an aid unless a test asks for one: these tests measure the filter (and
  // compare the aids against it); tests/system/platform.cpp covers the detection.
  c.platform.detect = false;
  return c;
}

}  // namespace imunav::test
