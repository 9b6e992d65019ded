// The logger firmware's calibration procedures, solved with Ceres:
//  - static segments found automatically in a recording (moving variance thresholds);
//  - the six-position accelerometer calibration: per-axis gain and offset such that the magnitude of
//    the corrected static specific force equals local gravity, and the full model with axis
//    misalignment when the poses allow it;
//  - the gyro bias from the same static segments;
//  - the magnetometer hard and soft iron by an ellipsoid fit.
// Everything is in the sensor axes. Functions never exit; bad input is std::invalid_argument.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/dataset.hpp"
#include "imunav/io/calibration.hpp"

namespace imunav::tuning {

// ---- Static segments -------------------------------------------------------------------------

struct StaticDetectionOptions {
  double window_s = 0.5;        // moving window of the variance statistics
  double min_duration_s = 1.0;  // shorter still intervals are not segments
  // Thresholds on the moving standard deviations (root of the sum of the three axes' variances);
  // <= 0: automatic, factor times the smallest moving value seen in the recording (the noise
  // floor), but at least the floor below.
  double accel_threshold_m_s2 = 0;
  double gyro_threshold_rad_s = 0;
  double auto_factor = 4.0;
  double accel_floor_m_s2 = 0.01;
  double gyro_floor_rad_s = 0.002;
};

struct StaticSegment {
  std::size_t first = 0, last = 0;  // sample indices into imu (inclusive); the centred window keeps
                                    // them at least half a window away from motion
  double t_start = 0, t_end = 0;
  Eigen::Vector3d mean_f = Eigen::Vector3d::Zero();  // m/s^2, sensor axes
  Eigen::Vector3d mean_w = Eigen::Vector3d::Zero();  // rad/s
  Eigen::Vector3d std_f = Eigen::Vector3d::Zero();   // per-axis sample standard deviation
  std::size_t samples() const { return last - first + 1; }
};

struct StaticDetection {
  std::vector<StaticSegment> segments;
  double accel_threshold_m_s2 = 0, gyro_threshold_rad_s = 0;  // as used
  std::vector<bool> is_static;                                // per IMU sample
};

// Needs at least two window lengths of samples; std::invalid_argument otherwise.
StaticDetection detect_static_segments(const std::vector<imunav::ImuSample>& imu, const StaticDetectionOptions& opt = {});

// ---- Accelerometer (six-position and full model) --------------------------------------------

enum class AccelModel {
  gain_offset,  // M = diag(k), 6 unknowns: needs >= 6 poses (the logger's six-position procedure)
  full,         // M upper triangular (3 gains + 3 misalignments; the remaining rotation is not
                // observable from magnitudes), 9 unknowns: needs >= 9 well-spread poses
};

struct AccelCalibrationOptions {
  double gravity_m_s2 = 9.80665;  // local gravity magnitude
  bool try_full = true;           // also fit the full model; used when the poses allow it
  // The full model is used when there are at least 9 segments and the smallest singular value of
  // its column-normalised Jacobian is at least this fraction of the largest.
  double min_relative_singular_value = 1e-3;
};

struct AccelCalibrationResult {
  io::TriadCorrection accel;          // the chosen model (report filled in)
  io::TriadCorrection gyro;           // bias from the static segments (matrix identity)
  AccelModel model = AccelModel::gain_offset;
  io::TriadCorrection gain_offset;    // always fitted
  io::TriadCorrection full;           // fitted when try_full and >= 9 segments
  bool full_fitted = false, full_usable = false;
  double rms_before_m_s2 = 0;     // RMS over segments of |f| - g, raw
  double rms_gain_offset_m_s2 = 0, rms_full_m_s2 = 0, rms_after_m_s2 = 0;
  double full_relative_singular_value = 0;
  std::size_t segments = 0;
  int iterations = 0;
  std::string message;            // why the full model was (not) used
};

// Fits the accelerometer to static mean specific forces (one per pose); needs >= 6 of them.
AccelCalibrationResult calibrate_accel(const std::vector<StaticSegment>& segments, const AccelCalibrationOptions& opt = {});

// ---- Magnetometer ellipsoid -----------------------------------------------------------------

struct MagCalibrationOptions {
  double field_ut = 0;  // > 0: the corrected magnitude (e.g. WMM at the place); 0: the mean raw magnitude
  std::size_t max_samples = 20000;  // evenly thinned to at most this many for the fit
  // The samples must cover the orientations: their spread along the narrowest principal axis at
  // least this many times the sample noise (1 for a static recording or a rotation about one axis).
  double min_coverage = 20;
  double max_soft_iron_condition = 3;  // a fitted M more anisotropic than this is refused
};

struct MagCalibrationResult {
  io::TriadCorrection mag;               // M = inverse soft iron (symmetric), bias = hard iron
  double field_ut = 0;               // the target magnitude
  double mean_before_ut = 0, std_before_ut = 0;  // magnitude spread of the raw samples
  double mean_after_ut = 0, std_after_ut = 0;    // and of the corrected ones (all samples)
  std::size_t samples = 0, used = 0;
  double narrowest_spread_ut = 0;  // standard deviation of the samples along their narrowest principal axis
  double noise_ut = 0;             // per-axis sample noise from second differences (an upper bound)
  double coverage = 0;             // narrowest_spread_ut / noise_ut
  int iterations = 0;
};

// Ellipsoid fit of raw magnetometer samples (sensor axes): an algebraic fit for the start, then
// Ceres on |M (m - b)| - B with M symmetric. Needs >= 9 samples that span an ellipsoid;
// std::invalid_argument when they do not cover the orientations or the fit is implausible.
MagCalibrationResult calibrate_mag(const std::vector<imunav::MagSample>& mag, const MagCalibrationOptions& opt = {});

}  // namespace imunav::tuning
