// A PX4 ULog (ulog.hpp) as a contract dataset: which uORB topics give the IMU, magnetometer,
// GNSS and reference streams, their units and frames, and what was dropped.
//
//   IMU    sensor_combined (gyro_rad[3], accelerometer_m_s2[3]; t = timestamp, the gyro's sample
//          time; accelerometer_timestamp_relative marks an invalid accelerometer sample), already
//          in the FRD body frame and calibrated by PX4. Without it: sensor_gyro (x, y, z) with
//          sensor_accel (x, y, z) interpolated to the gyro's times (instance 0 of each; board
//          frame, not calibrated: a warning says so).
//   mag    sensor_mag (x, y, z, gauss) or, without it, vehicle_magnetometer (magnetometer_ga[3]);
//          1 G = 100 uT. Of several instances the one whose median field magnitude lies in the
//          Earth's range (22-67 uT) with the steadiest magnitude is taken; each is described in
//          UlogConversion::mag_candidates.
//   GNSS   vehicle_gps_position or, without it, sensor_gps (instance 0): lat / lon as int32 1e-7
//          deg (lat, lon) or double deg (latitude_deg, longitude_deg); alt from alt_ellipsoid (mm)
//          or altitude_ellipsoid_m, else from the MSL height (alt, altitude_msl_m) with a warning;
//          h_acc = eph, v_acc = epv, s_acc = s_variance_m_s (PX4 fills it with the receiver's
//          speed accuracy, a 1-sigma); vn, ve, vd from vel_n_m_s .. vel_d_m_s where vel_ned_valid;
//          fix = fix_type for 3 (3D) .. 6 (RTK fixed), other fix types are counted and not used.
//          start_utc from time_utc_usec of the first fix.
//   truth  vehicle_global_position (lat, lon, alt_ellipsoid or alt, vel_n .. vel_d where logged)
//          with vehicle_attitude q (the nearest within 20 ms) as truth.csv: PX4's own EKF2
//          estimate from the same sensors, so DatasetInfo::truth_independent is false.
// Time: t = timestamp (or timestamp_sample where logged) / 1e6, seconds since the autopilot booted.
// Samples that are not strictly later than the previous one of their stream, or that hold
// non-finite values, are dropped and counted.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/ulog.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace imunav::io {

struct UlogOptions {
  Eigen::Matrix3d R_body_sensor = Eigen::Matrix3d::Identity();  // PX4's topics are FRD already
  bool truth = true;  // vehicle_global_position as truth.csv when logged
};

// What the conversion took and dropped (nothing dropped without a count).
struct UlogConversion {
  std::string imu_topic, mag_topic, gnss_topic, truth_topic;  // empty: none used
  int mag_instance = -1, gnss_instance = -1;                  // multi_id taken
  std::vector<std::string> mag_candidates;  // "sensor_mag 0: 1200 samples, median 48.3 uT (taken)"
  std::size_t imu_samples = 0, mag_samples = 0, gnss_fixes = 0, truth_samples = 0;
  std::size_t imu_dropped = 0, mag_dropped = 0, gnss_dropped = 0, truth_dropped = 0;  // non-finite or not later
  std::size_t accel_invalid = 0;  // sensor_combined samples with an invalid accelerometer stamp
  std::size_t gnss_no_fix = 0;    // fix_type below 3 or above 6: not used
  std::size_t gnss_alt_msl = 0;   // fixes whose alt is the MSL height (no ellipsoidal height logged)
  std::size_t imu_gaps = 0;       // IMU intervals longer than 3 x the median interval
  double largest_imu_gap_s = 0, largest_imu_gap_t = 0;
  double t_first = 0, t_last = 0;
  std::string start_utc;
  std::vector<std::string> unused_topics;  // "battery_status 0 (120 messages)"
};

// The dataset of a log; InputError (naming the file) if it has no IMU topic with two samples.
Dataset ulog_to_dataset(const UlogLog& log, const UlogOptions& options = {}, UlogConversion* conv = nullptr);

}  // namespace imunav::io
