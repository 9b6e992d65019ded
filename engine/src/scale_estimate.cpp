#include "imunav/engine/scale_estimate.hpp"

#include <cmath>

#include "imunav/base/error.hpp"
#include "imunav/engine/fuse.hpp"
#include "run_start.hpp"

namespace imunav::engine {
namespace {

// M = R_bs^T diag(1 / (1 + k)) R_bs over the corrected axes (k = 0 elsewhere).
Eigen::Matrix3d sensor_correction(const ScaleAxisEstimate (&axes)[3], const Eigen::Matrix3d& R_bs) {
  Eigen::Vector3d d = Eigen::Vector3d::Ones();
  for (int i = 0; i < 3; ++i)
    if (axes[i].corrected) d(i) = 1.0 / (1.0 + axes[i].k);
  return R_bs.transpose() * d.asDiagonal() * R_bs;
}

void judge(ScaleAxisEstimate (&axes)[3], const Eigen::Vector3d& k, const Eigen::Vector3d& sigma, double n_sigma) {
  for (int i = 0; i < 3; ++i) {
    axes[i].k = k(i);
    axes[i].sigma = sigma(i);
    axes[i].corrected = std::isfinite(k(i)) && std::isfinite(sigma(i)) && std::abs(k(i)) > n_sigma * sigma(i);
  }
}

}  // namespace

ScaleEstimate estimate_imu_scale(const imunav::Dataset& data, const imunav::Config& config,
                                 const ScaleEstimateOptions& opt) {
  if (!has_usable_gnss_inside_imu(data, config))
    throw InputError(data.dir, 0, "", "no usable GNSS fix: the IMU scale factors are not observable without one",
                     FieldKind::none);
  ScaleEstimate out;
  if (data.imu.size() >= 2) out.duration_s = data.imu.back().t - data.imu.front().t;

  // The batch engine forward with the scale-factor states: it decides the platform's aid, the
  // receiver latency, the GNSS correlation factor and the magnetometer verdict as fuse does.
  imunav::Config c = config;
  c.imu.scale_factor_states = true;
  c.smoother.enabled = false;
  c.output.rate_hz = 1e-3;
  const FuseSummary r = fuse(data, c, [](const imunav::TrajectoryRow&) {});
  if (!r.alignment.heading_known)
    throw InputError(data.dir, 0, "", "the heading never became known (no GNSS alignment): no scale factors estimated",
                     FieldKind::none);
  out.platform = r.platform.mode;
  out.gnss_time_offset_s = r.gnss_time_offset_s;
  if (r.gnss_correlation_estimate.status == "applied") out.gnss_correlation_noise_scale = r.gnss_correlation_estimate.noise_scale;
  out.mag_used = r.mag.fused > 0;
  if (config.mag.enabled && !data.mag.empty() && !out.mag_used)
    out.warnings.push_back("the magnetometer is left out: the batch engine did not fuse it (" + r.mag_judge.status + ")");
  for (const std::string& w : r.warnings) out.warnings.push_back(w);
  out.gnss_fused = r.gnss_position.fused;
  out.gnss_gated = r.gnss_position.gated;
  out.position_resets = r.gnss_position.resets;
  judge(out.gyro, r.scale_factors.gyro, r.scale_factors.gyro_sigma, opt.n_sigma);
  judge(out.accel, r.scale_factors.accel, r.scale_factors.accel_sigma, opt.n_sigma);
  const Eigen::Matrix3d& R_bs = data.info.R_body_sensor;
  out.gyro_matrix = sensor_correction(out.gyro, R_bs);
  out.accel_matrix = sensor_correction(out.accel, R_bs);
  return out;
}

}  // namespace imunav::engine
