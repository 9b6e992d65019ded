// A phone recording from the Sensor Logger app's CSV export (a folder of one CSV per sensor,
// docs/phone.md) as a contract dataset: the accelerometer resampled onto the gyroscope's time
// base, the phone's axes mapped to FRD, the location accuracies made 1-sigma figures.
//
//   Gyroscope.csv           time (ns since the Unix epoch), x, y, z in rad/s: the IMU time base.
//   TotalAcceleration.csv   x, y, z in m/s^2 with gravity (the raw accelerometer), or else
//   Accelerometer.csv +     the user acceleration plus the gravity estimate (both m/s^2), the
//   Gravity.csv             gravity interpolated to the accelerometer's times; either one is
//                           interpolated linearly to the gyroscope's times. On iOS without the
//                           app's "Standardise Units & Frames" (Metadata.csv: platform, and
//                           standardisation) the acceleration has the opposite sign: negated.
//   Magnetometer.csv        x, y, z in uT (the calibrated field; the Uncalibrated files are not used).
//   Location.csv            latitude, longitude, altitude (above the WGS84 ellipsoid);
//                           horizontalAccuracy, the radius of 68 % confidence, to the per-axis
//                           sigma R / sqrt(-2 ln 0.32) = R / 1.510; verticalAccuracy and
//                           speedAccuracy (68 %, one-dimensional) as 1-sigma; speed and bearing
//                           as vn, ve (vd empty) where both are valid and speed >= 0.5 m/s.
// Columns are found by name, in any order (the app writes time,seconds_elapsed,z,y,x). Samples
// are kept in the phone's axes (x right, y to the top edge, z out of the screen);
// info.R_body_sensor takes them to FRD. t = seconds since the whole UTC second before the first
// sample (start_utc). Rows with an empty value or a time not later than the previous row's are
// skipped and counted, and the first few are named by file and line in the report.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/decode_report.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace imunav::io {

// The phone's sensor axes to FRD: forward = the top edge (y), right = x, down = -z (out of the
// back): x_b = y_s, y_b = x_s, z_b = -z_s, i.e. roll, pitch, yaw = 180, 0, 90 deg.
Eigen::Matrix3d phone_axes_to_frd();

// The per-axis sigma of a circular 2-D Gaussian whose 68 % radius is `radius` (Android's
// Location accuracy): P(r < R) = 1 - exp(-R^2 / (2 sigma^2)) = 0.68 gives sigma = R / 1.5096.
double sigma_of_radius68(double radius);

// One sensor file's rows as read: time in ns (a double, so to 256 ns near 2024) and x, y, z;
// NaN where a cell was empty.
struct PhoneStream {
  std::string file;  // "Gyroscope.csv"; empty: not in the export
  std::vector<double> time_ns;
  std::vector<Eigen::Vector3d> v;
  std::vector<std::size_t> line;  // the row's line in the file
  bool present() const noexcept { return !file.empty(); }
};

// Location.csv: one vector per column, NaN where a cell was empty or the column is absent.
struct PhoneLocation {
  std::string file;
  std::vector<double> time_ns, lat, lon, alt, h_acc, v_acc, speed, bearing, s_acc, b_acc;
  std::vector<std::size_t> line;
};

// An export as read: its streams, Metadata.csv and the files that are not used.
struct PhoneExport {
  std::string dir;  // the folder, as given (messages name "<dir>/<file>:<line>")
  PhoneStream gyro, total_accel, user_accel, gravity, mag;
  PhoneLocation location;
  std::map<std::string, std::string> metadata;  // Metadata.csv: column -> the first row's cell
  std::vector<std::string> unused_files;        // "GyroscopeUncalibrated.csv", "Orientation.csv", ...
};

// True for a directory holding Gyroscope.csv and TotalAcceleration.csv (or Accelerometer.csv and
// Gravity.csv) and no imu.csv (that is a dataset directory).
bool is_phone_export(const std::string& dir);

// Reads the files of the export in `dir`; parse_phone_export() on text in memory (file name ->
// content; the fuzz target). InputError naming file, line and column for a missing column, a cell
// that is not a number, a `time` that is not nanoseconds since the Unix epoch, a Metadata.csv that
// is not a header and a row; and for a folder without the gyroscope and accelerometer files.
PhoneExport read_phone_export(const std::string& dir);
PhoneExport parse_phone_export(const std::map<std::string, std::string>& files, const std::string& dir);

struct PhoneOptions {
  Eigen::Matrix3d R_body_sensor = phone_axes_to_frd();  // --sensor-to-body-rpy overrides it
  double min_speed_for_bearing_m_s = 0.5;  // below: bearing meaningless, no velocity
};

// What the conversion took and skipped (nothing skipped without a count).
struct PhoneConversion {
  std::string platform, device, app_version;  // Metadata.csv ("android" / "ios"; empty: no Metadata.csv)
  std::string accel_source;                   // "TotalAcceleration.csv" or "Accelerometer.csv + Gravity.csv"
  bool accel_negated = false;                 // iOS without standardised frames
  struct Stream {
    // empty: an empty cell or a value beyond 1e9; not_later: out of order or a repeated time
    std::size_t rows = 0, used = 0, empty = 0, not_later = 0;
    double rate_hz = 0;                                        // from the median interval of the used rows
  };
  Stream gyro, accel, gravity, mag, location;
  std::size_t imu_samples = 0, mag_samples = 0, gnss_fixes = 0, gnss_velocities = 0;
  std::size_t imu_outside_accel = 0;  // gyroscope rows before the first or after the last accelerometer row
  std::size_t imu_in_accel_gap = 0;   // gyroscope rows inside a gap of the accelerometer (> 0.1 s and 5 x its interval)
  std::size_t accel_outside_gravity = 0, accel_in_gravity_gap = 0;  // the same for Accelerometer.csv + Gravity.csv
  std::size_t gnss_invalid = 0;         // no latitude / longitude / altitude, out of range, 0,0, or a negative horizontalAccuracy
  std::size_t gnss_no_h_acc = 0;        // horizontalAccuracy empty or 0: h_acc empty (the configured default is used)
  std::size_t gnss_no_velocity = 0;     // speed or bearing invalid, or slower than min_speed_for_bearing_m_s
  std::size_t imu_gaps = 0;             // IMU intervals longer than 3 x the median
  double largest_imu_gap_s = 0, largest_imu_gap_t = 0;
  double median_h_acc_radius_m = NAN;   // horizontalAccuracy as the app gives it (68 % radius)
  double t_first = 0, t_last = 0;
  std::string start_utc;
  DecodeReport report;  // every skipped row; the first 20 named by file and line
};

// The dataset of an export; InputError (naming the folder) if fewer than two IMU samples remain,
// or (Accelerometer.csv + Gravity.csv without Metadata.csv) if the platform, and so the sign of
// the acceleration, cannot be told.
Dataset phone_to_dataset(const PhoneExport& ex, const PhoneOptions& options = {}, PhoneConversion* conv = nullptr);

}  // namespace imunav::io
