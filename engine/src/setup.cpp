#include "setup.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "imunav/base/error.hpp"
#include "imunav/earth/magnetic.hpp"
#include "text.hpp"

namespace imunav::engine {
namespace {

double median_interval(const std::vector<imunav::ImuSample>& imu) {
  std::vector<double> dt(imu.size() - 1);
  for (std::size_t i = 1; i < imu.size(); ++i) dt[i - 1] = imu[i].t - imu[i - 1].t;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

// Reference location: configured, else the first usable GNSS fix (returned; nullptr if none).
const imunav::GnssSample* choose_reference(const imunav::Dataset& data, const imunav::Config& config, FuseSummary& sum) {
  const imunav::GnssSample* first_fix = nullptr;
  if (config.gnss.enabled)
    for (const auto& g : data.gnss)
      if (gnss_usable(g, config.gnss)) {
        first_fix = &g;
        break;
      }
  if (config.reference.set) {
    sum.reference = {config.reference.lat_deg, config.reference.lon_deg, config.reference.alt_m};
    sum.reference_source = "config";
  } else if (first_fix) {
    sum.reference = {first_fix->lat_deg, first_fix->lon_deg, first_fix->alt_m};
    sum.reference_source = "first_fix";
  } else {
    sum.reference_source = "none";
    sum.warnings.push_back(
        "no GNSS fix and no configured reference: positions are relative to the start (n, e, d), lat/lon/alt "
        "are left empty, the map files hold no fused track, and gravity and the geomagnetic field are taken at "
        "0 N 0 E 0 m (give reference.lat_deg/lon_deg/alt_m for them)");
  }
  return first_fix;
}

// Earth models at the reference: gravity (returned) and the geomagnetic field at the date.
earth::TangentGravity earth_models(const imunav::Dataset& data, const imunav::Config& config, FuseSummary& sum) {
  const earth::TangentGravity tg = earth::tangent_gravity(sum.reference);
  sum.gravity_m_s2 = tg.g0;
  sum.start_utc = !config.start_utc.empty() ? config.start_utc : data.info.start_utc;
  if (sum.start_utc.empty()) {
    sum.decimal_year = earth::wmm_for_date(2025.0).decimal_year;  // the newest shipped model's epoch
    sum.warnings.push_back("no start_utc in dataset.json or config: geomagnetic field taken at " +
                           number_text(sum.decimal_year, 6));
  } else {
    sum.decimal_year = earth::decimal_year_from_iso8601(sum.start_utc);
  }
  // The model of the recording's date (WMM2015v2, WMM2020 or WMM2025). The field changes by
  // ~0.1 %/year: outside every model the nearest valid epoch is a far better guess than no field.
  const earth::WmmChoice model = earth::wmm_for_date(sum.decimal_year);
  if (model.clamped) {
    sum.warnings.push_back("recording date " + number_text(sum.decimal_year, 6) + " is outside the shipped magnetic "
                           "models (WMM2015v2 to WMM2025): geomagnetic field of " + model.title + " taken at " +
                           number_text(model.decimal_year, 6));
    sum.decimal_year = model.decimal_year;
  }
  sum.magnetic_model = model.title;
  const earth::MagneticField wmm(model.name);
  sum.field_ned_ut = wmm.field_ned_ut(sum.reference, sum.decimal_year);
  sum.declination_deg = wmm.declination_deg(sum.reference, sum.decimal_year);
  return tg;
}

// The filter's parameters in its navigation frame, and the GNSS and magnetometer gates.
void filter_params(const imunav::Config& config, const earth::TangentGravity& tg, Setup& su) {
  su.params.imu_sample_rate_hz = su.fs;
  // Gravity g_n(p) = g0_n + diag(gradient) p in the filter's frame: in ENU the vertical flips
  // sign (g_up = -g0 + G_d up) and the horizontal gradients swap places.
  su.nav = NavFrame::make(config.frame);
  su.params.gravity.g0_n = su.nav.in(Eigen::Vector3d(0, 0, tg.g0));
  su.params.gravity.gradient = su.nav.C.cwiseAbs() * tg.gradient;
  const imunav::ProcessNoiseConfig& pn = config.process_noise;
  su.params.noise = {pn.gyroscope_noise,          pn.accelerometer_noise,     pn.gyroscope_bias_noise,
                     pn.accelerometer_bias_noise, pn.geomagnetic_vector_noise, pn.magnetometer_bias_noise};
  // Read by the scale-factor layout only (imu.scale_factor_states).
  su.params.scale_noise.gyroscope_scale_noise.setConstant(config.imu.scale_noise_gyro);
  su.params.scale_noise.accelerometer_scale_noise.setConstant(config.imu.scale_noise_accel);
  su.gate_gnss = fusion::chi_square_quantile<double>(3, config.gnss.gate_probability);
  su.gate_gnss_h = fusion::chi_square_quantile<double>(2, config.gnss.gate_probability);
  su.gate_mag = fusion::chi_square_quantile<double>(3, config.mag.gate_probability);
}

}  // namespace

MotionDetections detect_motion(const imunav::Config& config, double g0, const Setup& su) {
  const std::vector<imunav::ImuSample>& imu = *su.imu;
  // The leveling window's mean rate, when it was still, is the gyro's zero-rate offset.
  const Eigen::Vector3d w0_s = su.still.still ? Eigen::Vector3d(su.R_bs.transpose() * su.still.w_b) : Eigen::Vector3d::Zero();
  return {detect_still(imu, su.R_bs, su.fs, g0, config.zupt, w0_s), detect_steps(imu, su.fs, g0, config.walking)};
}

void enable_motion_aids(const imunav::Config& config, double g0, bool vehicle, bool walking, Setup& su,
                        MotionDetections* detected) {
  su.nhc_on = vehicle;
  su.walk_on = walking;
  su.zupt_on = config.zupt.enabled || su.nhc_on || su.walk_on;
  if (su.zupt_on || su.walk_on) {
    MotionDetections own;
    if (!detected) own = detect_motion(config, g0, su);
    MotionDetections& m = detected ? *detected : own;
    if (su.zupt_on) su.still_det = std::move(m.still);
    if (su.walk_on) su.steps = std::move(m.steps);
  }
  const Eigen::Vector3d& mount = config.vehicle.mount_rpy_deg;
  su.C_vb = fusion::quat_from_euler(mount.x() * kDeg, mount.y() * kDeg, mount.z() * kDeg).toRotationMatrix();
  // A smooth constant acceleration looks still to the detector (|f| ~ g, no rotation): in vehicle
  // mode the ZUPT is gated at least as strictly as the non-holonomic constraint.
  su.gate_zupt = fusion::chi_square_quantile<double>(
      3, su.nhc_on ? std::min(config.zupt.gate_probability, config.vehicle.gate_probability) : config.zupt.gate_probability);
  su.gate_zupt_aided = std::min(su.gate_zupt, fusion::chi_square_quantile<double>(3, config.zupt.aided_gate_probability));
  su.gate_nhc = fusion::chi_square_quantile<double>(2, config.vehicle.gate_probability);
  su.gate_step = fusion::chi_square_quantile<double>(3, config.walking.gate_probability);
}

Setup make_setup(const imunav::Dataset& data, const imunav::Config& config, FuseSummary& sum) {
  Setup su;
  // Sensor axes -> FRD body.
  su.imu = &data.imu;
  su.R_bs = data.info.R_body_sensor;
  su.nominal_dt = config.imu_sample_rate_hz > 0 ? 1.0 / config.imu_sample_rate_hz : median_interval(data.imu);
  if (!(su.nominal_dt > 0))
    throw InputError(data.dir, 0, "t", "cannot determine the IMU sample interval from the time stamps",
                     FieldKind::none);
  su.fs = 1.0 / su.nominal_dt;
  sum.imu_sample_rate_hz = su.fs;

  const imunav::GnssSample* first_fix = choose_reference(data, config, sum);
  su.frame = earth::LocalFrame(sum.reference);
  const earth::TangentGravity tg = earth_models(data, config, sum);
  filter_params(config, tg, su);
  enable_motion_aids(config, tg.g0, config.vehicle.enabled, config.walking.enabled, su);
  su.mag_on = config.mag.enabled && !data.mag.empty();
  if (config.mag.bias_known()) {  // a known hard iron: the bias state starts there
    su.mag_bias0 = config.mag.bias_ut;
    su.sigma_mag_bias0 = config.mag.bias_sigma_ut;
  }
  su.gnss_on = config.gnss.enabled && first_fix != nullptr;
  return su;
}

}  // namespace imunav::engine
