#include "online_config.hpp"

#include <cmath>
#include <string>

#include "imunav/base/error.hpp"
#include "imunav/base/rpy_and_dates.hpp"
#include "imunav/online/c_config.hpp"

namespace imunav::engine {
namespace {

using online::c_config_detail::put;  // Eigen (double) -> the C API's float arrays
// Eigen (double) -> the engine's Eigen members in its precision.
template <typename T>
void put(const Eigen::Vector3d& v, fusion::Vec3<T>& out) {
  out = v.cast<T>();
}
template <typename T>
void put(const Eigen::Matrix3d& R, fusion::Mat3<T>& out) {
  out = R.cast<T>();
}

// The process noises into `noise`, the sensor axes (IMU and magnetometer) and the GNSS lever arm
// into `axes`: the C struct (both) or Config<T> (its noise, itself).
template <class Noise, class Axes>
void put_noise_and_axes(const imunav::Dataset& data, const imunav::Config& config, Noise& noise, Axes& axes) {
  const imunav::ProcessNoiseConfig& n = config.process_noise;
  put(n.gyroscope_noise, noise.gyroscope_noise);
  put(n.accelerometer_noise, noise.accelerometer_noise);
  put(n.gyroscope_bias_noise, noise.gyroscope_bias_noise);
  put(n.accelerometer_bias_noise, noise.accelerometer_bias_noise);
  put(n.geomagnetic_vector_noise, noise.geomagnetic_vector_noise);
  put(n.magnetometer_bias_noise, noise.magnetometer_bias_noise);
  put(data.info.R_body_sensor, axes.R_bs);
  put(data.info.R_body_sensor, axes.R_bs_mag);
  put(data.info.gnss_lever_arm_b, axes.lever_arm_b);
}

}  // namespace

imunav_online_config c_config_of(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                                 const Setup& su, const FuseSummary& fs_sum, bool seeded) {
  imunav_online_config c = online::default_c_config();
  c.imu_rate_hz = static_cast<float>(su.fs);
  put_noise_and_axes(data, config, c, c);
  c.horizon_s = static_cast<float>(opt.horizon_s);
  c.level_window_s = static_cast<float>(config.init.still_window_s);
  const std::string& hs = config.init.heading_source;
  if (hs == "auto") c.heading_source = IMUNAV_HEADING_AUTO;
  else if (hs == "mag") c.heading_source = IMUNAV_HEADING_MAG;
  else if (hs == "course") c.heading_source = IMUNAV_HEADING_GNSS;
  else if (hs == "fixed" && seeded) c.heading_source = IMUNAV_HEADING_AUTO;  // the seed has it
  else
    throw InputError("config", 0, "init.heading_source",
                     "'" + hs + "' is not an alignment the online engine has (auto, mag or course)", FieldKind::key);
  // The WMM field at the reference (the first usable fix) on the recording's date.
  if (fs_sum.reference_source != "none") put(fs_sum.field_ned_ut, c.field_n_uT);
  c.use_gnss_velocity = config.gnss.use_velocity;
  c.use_mag = su.mag_on;
  c.vehicle = config.vehicle.enabled;
  c.walking = config.walking.enabled;
  c.default_h_acc_m = static_cast<float>(config.gnss.default_h_acc_m);
  c.default_v_acc_m = static_cast<float>(config.gnss.default_v_acc_m);
  c.default_s_acc_m_s = static_cast<float>(config.gnss.default_s_acc_m_s);
  c.position_noise_scale = static_cast<float>(config.gnss.position_noise_scale * config.gnss.correlation_noise_scale);
  c.velocity_noise_scale = static_cast<float>(config.gnss.velocity_noise_scale);
  c.mag_noise_uT = static_cast<float>(config.mag.noise_ut);
  const Eigen::Vector3d& mount = config.vehicle.mount_rpy_deg;  // as the batch engine's (setup.cpp)
  put(imunav::rotation_from_rpy_deg(mount.x(), mount.y(), mount.z()), c.C_vb);
  return c;
}

template <typename T>
void refine(online::Config<T>& k, const imunav::Dataset& data, const imunav::Config& config, const Setup* su) {
  put_noise_and_axes(data, config, k.noise, k);
  const imunav::InitConfig& ic = config.init;
  k.sigma_roll_pitch_rad = T(ic.sigma_roll_pitch_deg * kDeg);
  k.sigma_velocity_m_s = T(ic.sigma_velocity_m_s);
  k.sigma_gyro_bias_rad_s = T(ic.sigma_gyro_bias_deg_s * kDeg);
  k.sigma_accel_bias_m_s2 = T(ic.sigma_accel_bias_m_s2);
  k.sigma_field_uT = T(ic.sigma_mag_field_ut);
  k.sigma_mag_bias_uT = T(ic.sigma_mag_bias_ut);
  k.course_min_speed_m_s = T(ic.course_min_speed_m_s);
  k.alignment_min_dv_m_s = T(ic.alignment_min_dv_m_s);
  k.alignment_max_sigma_yaw_rad = T(ic.alignment_max_sigma_yaw_deg * kDeg);
  const imunav::GnssConfig& g = config.gnss;
  k.default_h_acc_m = T(g.default_h_acc_m);
  k.default_v_acc_m = T(g.default_v_acc_m);
  k.default_s_acc_m_s = T(g.default_s_acc_m_s);
  k.position_noise_scale = T(g.position_noise_scale * g.correlation_noise_scale);
  k.velocity_noise_scale = T(g.velocity_noise_scale);
  k.reset_after_gated = g.reset_after_gated;
  const imunav::MagConfig& m = config.mag;
  k.mag_noise_uT = T(m.noise_ut * (su ? su->mag_noise_scale : 1.0));
  k.mag_magnitude_limit = T(m.magnitude_limit_pct / 100);
  k.mag_magnitude_tolerance = T(m.magnitude_tolerance_pct / 100);
  k.mag_inclination_limit_rad = T(m.inclination_limit_deg * kDeg);
  k.mag_inclination_tolerance_rad = T(m.inclination_tolerance_deg * kDeg);
  const imunav::ZuptConfig& z = config.zupt;
  k.zupt_window_s = T(z.window_s);
  k.zupt_rate_hz = T(z.update_rate_hz);
  k.zupt_noise_m_s = T(z.velocity_noise_m_s);
  k.zupt_max_speed_m_s = T(z.max_speed_m_s);
  k.zupt_aided_window_s = T(z.aided_window_s);
  k.zaru = z.zaru;
  k.zaru_noise_rad_s = T(z.rate_noise_rad_s);
  k.still.accel_std_m_s2 = T(z.accel_std_m_s2);
  k.still.gravity_tol_m_s2 = T(z.accel_gravity_tol_m_s2);
  k.still.gyro_rad_s = T(z.gyro_rad_s);
  const imunav::VehicleConfig& v = config.vehicle;
  k.still.accel_change_m_s2 = T(v.still_accel_change_m_s2);
  k.vehicle_rate_hz = T(v.update_rate_hz);
  k.vehicle_lateral_noise_m_s = T(v.lateral_noise_m_s);
  k.vehicle_vertical_noise_m_s = T(v.vertical_noise_m_s);
  k.vehicle_min_speed_m_s = T(v.min_speed_m_s);
  const imunav::WalkingConfig& w = config.walking;
  k.walking_speed_noise_m_s = T(w.speed_noise_m_s);
  k.walking_lateral_noise_m_s = T(w.lateral_noise_m_s);
  k.walking_vertical_noise_m_s = T(w.vertical_noise_m_s);
  k.steps.peak_threshold_m_s2 = T(w.peak_threshold_m_s2);
  k.steps.smoothing_s = T(w.smoothing_s);
  k.steps.min_step_interval_s = T(w.min_step_interval_s);
  k.steps.max_step_interval_s = T(w.max_step_interval_s);
  k.steps.weinberg = w.step_length_model == "weinberg";
  k.steps.weinberg_k = T(w.weinberg_k);
  k.steps.step_length_m = T(w.step_length_m);
  if (!su) return;
  k.gravity_m_s2 = T(su->params.gravity.g0_n.norm());  // the host's at its reference
  k.C_vb = su->C_vb.cast<T>();
  k.gnss_gate_nis3 = T(su->gate_gnss);
  k.gnss_gate_nis2 = T(su->gate_gnss_h);
  k.mag_gate_nis = T(su->gate_mag);
  k.zupt_gate_nis = T(su->gate_zupt);
  k.zupt_aided_gate_nis = T(su->gate_zupt_aided);
  k.vehicle_gate_nis = T(su->gate_nhc);
  k.walking_gate_nis = T(su->gate_step);
  k.walking_gnss_gap_s = T(su->walk_min_gnss_gap_s);  // 0 for a configured walker: every step
}

template void refine<float>(online::Config<float>&, const imunav::Dataset&, const imunav::Config&, const Setup*);
template void refine<double>(online::Config<double>&, const imunav::Dataset&, const imunav::Config&, const Setup*);

imunav_online_config online_config(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                                   OnlineRunSummary& sum) {
  if (data.imu.size() < 2) throw InputError(data.dir, 0, "imu.csv", "fewer than two IMU samples", FieldKind::none);
  FuseSummary fs_sum;
  const Setup su = make_setup(data, config, fs_sum);
  for (const std::string& w : fs_sum.warnings) sum.warnings.push_back(w);
  return c_config_of(data, config, opt, su, fs_sum);
}

}  // namespace imunav::engine
