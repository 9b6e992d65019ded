// Complete simulated datasets (docs/dataset-format.md) with ground truth, from a scenario.
//
//   imu.csv    exact interval averages of the scenario's motion (exact_imu) in the sensor axes
//              (v_sensor = R_body_sensor^T v_body) with the IMU error model (sensors.hpp),
//              stamps k / rate (+ jitter), missing samples left out
//   mag.csv    the WMM2025 field at the true position and date (start_utc + t), rotated from the
//              local NED at the position into the start's tangent plane and into the sensor axes,
//              disturbance episodes added, then the magnetometer error model
//   gnss.csv   the antenna (body origin + R_nb lever arm) position and velocity at t - latency
//              with the GNSS error model; lat/lon/alt WGS84, vn,ve,vd in the local NED at the
//              fix, h_acc/v_acc/s_acc the reported accuracies, fix the configured fix code
//   truth.csv  at truth_rate_hz: the body origin's lat/lon/alt, vn,ve,vd and q_nb in the NED
//              axes of the tangent plane about the start point
//   dataset.json  name, description, start_utc, time_origin, sensor_to_body, gnss_lever_arm_m
// Each sensor draws from its own random stream (stream_seed(seed, k)), so the same seed gives
// byte-identical files and changing one sensor leaves the others' noise unchanged.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/dataset.hpp"
#include "imunav/sim/scenario.hpp"

namespace imunav::sim {

struct SimulationReport {
  double duration_s = 0;
  std::size_t imu_samples = 0, imu_dropped = 0;
  std::size_t mag_samples = 0;
  std::size_t gnss_fixes = 0;            // written
  std::size_t gnss_outage_slots = 0;     // fix slots inside outages (or before first_fix_s), not written
  std::vector<double> gnss_outlier_t;    // stamps of the written fixes that carry an outlier
  std::size_t truth_samples = 0;
  Eigen::Vector3d gyro_turn_on_bias = Eigen::Vector3d::Zero();   // rad/s, sensor axes
  Eigen::Vector3d accel_turn_on_bias = Eigen::Vector3d::Zero();  // m/s^2, sensor axes
  Eigen::Vector3d gyro_bias_end = Eigen::Vector3d::Zero();       // total bias at the end
  Eigen::Vector3d accel_bias_end = Eigen::Vector3d::Zero();
  double gravity_m_s2 = 0;
};

// The stream numbers of stream_seed() for each sensor.
enum SimulationStream : std::uint64_t { kImuErrors = 1, kImuTiming = 2, kMagErrors = 3, kGnssErrors = 4 };

// The scenario's gravity (WGS84 normal gravity linearised about the start, as the filter's).
fusion::Gravity<double> scenario_gravity(const Scenario& sc);

// Simulates the whole scenario. std::runtime_error for a scenario that cannot be simulated
// (e.g. fewer than two IMU samples).
imunav::Dataset simulate(const Scenario& sc, std::uint64_t seed, SimulationReport* report = nullptr);

}  // namespace imunav::sim
