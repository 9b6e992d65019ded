// IMU scale factors estimated from a recording with GNSS (`imunav calibrate scale`): the
// recording runs forward through the batch engine with the scale-factor states
// (imu.scale_factor_states, fusion ScaleFactors layout: w_meas = (1 + k_g) w + b_g,
// f_meas = (1 + k_a) f + b_a per body axis, random walks), deciding by itself as `fuse` does
// (the platform's aid, the receiver latency, the GNSS correlation factor, the magnetometer verdict).
// An axis whose estimate stands clear of its 1-sigma (|k| > n_sigma sigma) is corrected; the
// others are left alone, so that a recording without the excitation to tell a scale error
// (a straight drive, no turns) corrects nothing.
//
// The correction in the sensor axes, where a calibration file applies it (io/calibration.hpp,
// w_corrected = M (w - b)): M = R_bs^T diag(1 / (1 + k)) R_bs, R_bs the sensor-to-body rotation,
// with k = 0 on the axes not corrected. The batch engine, its smoother and the tuner then run the
// 22 states on corrected samples (`imunav fuse --calibration`), where `fuse --scale-factors`
// would carry the states through every run.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"

namespace imunav::engine {

struct ScaleEstimateOptions {
  double n_sigma = 3.0;  // an axis is corrected when |k| > n_sigma * sigma
};

struct ScaleAxisEstimate {
  double k = 0, sigma = 0;  // relative scale error and its 1-sigma at the end of the recording
  bool corrected = false;
};

struct ScaleEstimate {
  ScaleAxisEstimate gyro[3], accel[3];  // body axes x, y, z (FRD)
  Eigen::Matrix3d gyro_matrix = Eigen::Matrix3d::Identity();   // M_g, sensor axes
  Eigen::Matrix3d accel_matrix = Eigen::Matrix3d::Identity();  // M_a, sensor axes
  bool any_gyro() const { return gyro[0].corrected || gyro[1].corrected || gyro[2].corrected; }
  bool any_accel() const { return accel[0].corrected || accel[1].corrected || accel[2].corrected; }
  // What the run decided.
  std::string platform = "none";
  double gnss_time_offset_s = 0, gnss_correlation_noise_scale = 1;
  bool mag_used = false;
  double duration_s = 0;  // recording time
  // The run's GNSS position updates: fused, gated, and the position resets it needed.
  std::size_t gnss_fused = 0, gnss_gated = 0, position_resets = 0;
  std::vector<std::string> warnings;
};

// Throws InputError (naming the recording) when it has no usable GNSS fix: without one the scale
// errors are not observable.
ScaleEstimate estimate_imu_scale(const imunav::Dataset& data, const imunav::Config& config,
                                 const ScaleEstimateOptions& opt = {});

}  // namespace imunav::engine
