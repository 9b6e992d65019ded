// Simulated drives shared by the tuning tests (tune.cpp, honest.cpp): a 100 s car drive with
// turns, speed changes and a climb, two receivers, and the filter configuration that matches the
// simulated sensors.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/sensors.hpp"
#include "imunav/sim/simulate.hpp"
#include "imunav/tuning/tune.hpp"
#include "support/matching_config.hpp"

namespace imunav::test_tune {

using nlohmann::json;

// A 100 s drive with turns, speed changes and a climb: the excitation that makes the IMU noises
// visible in the innovations.
inline json drive_segments() {
  return json::array({
      {{"hold", {{"duration_s", 5}}}},
      {{"accelerate", {{"to_speed_mps", 10}, {"duration_s", 5}}}},
      {{"turn", {{"radius_m", 40}, {"angle_deg", 90}, {"roll_deg", -3}}}},
      {{"cruise", {{"duration_s", 4}}}},
      {{"turn", {{"rate_deg_s", -12}, {"angle_deg", 120}, {"roll_deg", 3}}}},
      {{"accelerate", {{"to_speed_mps", 15}, {"duration_s", 5}}}},
      {{"climb", {{"angle_deg", 4}, {"duration_s", 8}}}},
      {{"turn", {{"radius_m", 60}, {"angle_deg", 180}, {"roll_deg", -4}}}},
      {{"accelerate", {{"to_speed_mps", 8}, {"duration_s", 5}}}},
      {{"turn", {{"rate_deg_s", 15}, {"angle_deg", 150}, {"roll_deg", 3}}}},
      {{"cruise", {{"duration_s", 4}}}},
      {{"stop", {{"duration_s", 5}}}},
      {{"hold", {{"duration_s", 4}}}},
  });
}

inline json start() {
  return {{"lat_deg", 48.1372}, {"lon_deg", 11.5756}, {"alt_m", 560.0}, {"utc", "2025-06-01T09:30:00Z"}, {"course_deg", 30}};
}

// Consumer-grade IMU errors: white noise, bias random walk, turn-on bias; nothing the filter does
// not model (no scale factor, misalignment or quantisation).
inline json imu_model() {
  return {{"rate_hz", 100},
          {"gyro_noise_density", 8.7e-4},   // 0.05 deg/s/sqrt(Hz)
          {"gyro_bias_random_walk", 1e-5},
          {"gyro_turn_on_bias", 0.002},
          {"accel_noise_density", 4e-3},    // 400 ug/sqrt(Hz)
          {"accel_bias_random_walk", 1e-4},
          {"accel_turn_on_bias", 0.05}};
}

// Precise receiver (RTK grade) at 10 Hz and a quiet magnetometer: the innovations resolve the
// IMU noise (truth-free identification).
inline json precise_scenario() {
  return {{"name", "tune-precise"},
          {"start", start()},
          {"segments", drive_segments()},
          {"imu", imu_model()},
          {"gnss", {{"rate_hz", 10}, {"horizontal_sigma_m", 0.01}, {"vertical_sigma_m", 0.02},
                    {"velocity_sigma_m_s", 0.005}, {"velocity", true}, {"fix", 3}}},
          {"truth_rate_hz", 10}};
}

// A consumer receiver at 1 Hz (2 m) with one outage: what tuning against a reference improves.
inline json consumer_scenario() {
  return {{"name", "tune-consumer"},
          {"start", start()},
          {"segments", drive_segments()},
          {"imu", imu_model()},
          {"gnss", {{"rate_hz", 1}, {"horizontal_sigma_m", 2.0}, {"vertical_sigma_m", 3.0},
                    {"velocity_sigma_m_s", 0.1}, {"velocity", true}, {"fix", 3},
                    {"outages", json::array({{{"start_s", 45}, {"end_s", 60}}})}}},
          {"mag", {{"rate_hz", 50}, {"noise_ut", 0.5}, {"hard_iron_ut", {2.0, -1.0, 3.0}}}},
          {"truth_rate_hz", 10}};
}

// A phone-grade receiver: 1 Hz fixes whose 3 m error wanders with a 30 s correlation time (what
// multipath and the atmosphere do), reporting its accuracy truthfully; no magnetometer.
inline json phone_scenario() {
  return {{"name", "tune-phone"},
          {"start", start()},
          {"segments", drive_segments()},
          {"imu", imu_model()},
          {"gnss", {{"rate_hz", 1}, {"horizontal_sigma_m", 3.0}, {"vertical_sigma_m", 5.0}, {"correlation_s", 30.0},
                    {"velocity_sigma_m_s", 0.2}, {"velocity", true}, {"fix", 3}}},
          {"truth_rate_hz", 10}};
}

inline imunav::Dataset simulate(const json& scenario, std::uint64_t seed) {
  const sim::Scenario sc = sim::scenario_from_json(scenario, "test_tune", sim::PresetDirs{});
  imunav::Dataset d = sim::simulate(sc, seed);
  d.info.name = sc.name + "-seed" + std::to_string(seed);
  return d;
}

// The filter configuration that matches the simulated sensors (sim::matching_process_noise).
inline imunav::Config matching_config(const json& scenario, double mag_noise) {
  const sim::Scenario sc = sim::scenario_from_json(scenario, "test_tune", sim::PresetDirs{});
  const fusion::ProcessNoise<double> q = sim::matching_process_noise(sc.imu);
  imunav::Config c = imunav::test::plain_config();
  c.imu_sample_rate_hz = sc.imu.rate_hz;
  c.process_noise.gyroscope_noise = q.gyroscope_noise;
  c.process_noise.accelerometer_noise = q.accelerometer_noise;
  c.process_noise.gyroscope_bias_noise = q.gyroscope_bias_noise;
  c.process_noise.accelerometer_bias_noise = q.accelerometer_bias_noise;
  c.process_noise.geomagnetic_vector_noise.setConstant(1e-10);
  c.process_noise.magnetometer_bias_noise.setConstant(1e-10);
  c.mag.noise_ut = mag_noise;
  return c;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline void print_iteration(const tuning::TuneIteration& it) {
  std::printf("    iter %2d cost %.8g", it.iteration, it.cost);
  for (double v : it.values) std::printf(" %.4g", v);
  std::printf("\n");
}

// The figures of an assess() result on one line.
inline void print_consistency(const char* what, const tuning::Consistency& c) {
  std::printf("  %s: horizontal RMS %.3f m, error/sigma %.2f", what, c.errors.horizontal_rms_m, c.error_to_sigma);
  for (const auto& s : c.streams) std::printf(", %s NIS %.2f/%g", s.stream.c_str(), s.mean_nis, s.dof);
  std::printf("\n");
}

// Honest sigmas: RMS error / RMS sigma in [0.7, 1.5], every mean NIS in [0.5, 2] x dof.
inline void expect_honest(const tuning::Consistency& c, const std::string& what) {
  EXPECT_GE(c.error_to_sigma, 0.7) << what;
  EXPECT_LE(c.error_to_sigma, 1.5) << what;
  for (const auto& s : c.streams) {
    EXPECT_GE(s.nis_ratio(), 0.5) << what << " " << s.stream;
    EXPECT_LE(s.nis_ratio(), 2.0) << what << " " << s.stream;
  }
}

}  // namespace imunav::test_tune
