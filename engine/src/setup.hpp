// Everything a pass of the filter over a dataset needs that does not change between passes
// (engine internal): the body-frame IMU, the reference frame and earth models, the filter
// parameters and gates, the motion aids, the leveling and the initial position.
#pragma once

#include <algorithm>

#include <array>

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/motion_aids.hpp"
#include "imunav/fusion/filter.hpp"
#include "nav_frame.hpp"

namespace imunav::engine {

using Filter = fusion::ErrorStateFilter<double>;
constexpr double kDeg = M_PI / 180.0;

inline bool gnss_usable(const imunav::GnssSample& g, const imunav::GnssConfig& c) { return g.fix < 0 || g.fix >= c.min_fix; }
inline bool has_velocity(const imunav::GnssSample& g) { return g.v_ned.allFinite(); }
// The sample's largest |component| over its sensor's range (raw sensor axes; imu.saturation_*,
// 0: unknown): >= 1 is saturated (counted and reported; the sample is still used).
inline double saturation_ratio(const imunav::ImuSample& s, const imunav::ImuConfig& c) {
  const double ra = c.saturation_accel_m_s2 > 0 ? s.f_s.cwiseAbs().maxCoeff() / c.saturation_accel_m_s2 : 0.0;
  const double rg = c.saturation_gyro_rad_s > 0 ? s.w_s.cwiseAbs().maxCoeff() / c.saturation_gyro_rad_s : 0.0;
  return std::max(ra, rg);
}
// North and east given (vd may be empty: NMEA RMC / VTG, phones): any velocity at all.
inline bool has_horizontal_velocity(const imunav::GnssSample& g) { return g.v_ned.head<2>().allFinite(); }
// The fix's reported 1-sigma accuracies, or the configured defaults where the receiver gives none.
inline double h_acc_of(const imunav::GnssSample& g, const imunav::GnssConfig& c) {
  return std::isfinite(g.h_acc_m) ? g.h_acc_m : c.default_h_acc_m;
}
inline double v_acc_of(const imunav::GnssSample& g, const imunav::GnssConfig& c) {
  return std::isfinite(g.v_acc_m) ? g.v_acc_m : c.default_v_acc_m;
}
inline double s_acc_of(const imunav::GnssSample& g, const imunav::GnssConfig& c) {
  return std::isfinite(g.s_acc_m_s) ? g.s_acc_m_s : c.default_s_acc_m_s;
}

// Mean specific force and rate over the leveling window, and whether it looked stationary.
struct StillWindow {
  Eigen::Vector3d f_b = Eigen::Vector3d::Zero(), w_b = Eigen::Vector3d::Zero();
  bool still = false;
  double t_end = 0;
};

struct Setup {
  // IMU sample k in the body frame, rotated when used (a body-frame copy of an hour at 400 Hz
  // would be 69 MB written once and read once).
  const std::vector<imunav::ImuSample>* imu = nullptr;
  Eigen::Matrix3d R_bs = Eigen::Matrix3d::Identity();  // sensor axes -> FRD body
  Eigen::Vector3d f_b(std::size_t k) const { return R_bs * (*imu)[k].f_s; }
  Eigen::Vector3d w_b(std::size_t k) const { return R_bs * (*imu)[k].w_s; }
  double fs = 0, nominal_dt = 0;
  earth::LocalFrame frame{earth::Geodetic{}};
  NavFrame nav;
  fusion::FilterParams<double> params;
  StillWindow still;
  double roll = 0, pitch = 0;
  // A start in motion leveled from the first fixes' velocities (initial_alignment.cpp): the yaw
  // the same fit gives, rad, and its 1-sigma (NaN: no fit, or one whose fixes changed their
  // velocity by less than init.alignment_min_dv_m_s). Taken as the heading when the sigma is
  // within init.alignment_max_sigma_yaw_deg, or when the in-motion alignment never happens.
  double start_yaw = NAN, start_sigma_yaw = NAN;
  bool mag_on = false, gnss_on = false;
  // The magnetometer judge's decision (mag_check.hpp): fuse at all, the noise multiplier, and
  // the bias state's prior (body axes; sigma 0: init.sigma_mag_bias_ut).
  bool mag_fuse = true;
  double mag_noise_scale = 1.0;
  Eigen::Vector3d mag_bias0 = Eigen::Vector3d::Zero(), sigma_mag_bias0 = Eigen::Vector3d::Zero();
  std::vector<std::array<double, 2>> mag_excluded;  // time spans the judge found off the model: not fused
  Eigen::Vector3d sigma_p0 = Eigen::Vector3d::Constant(1e-3);
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  // Initial velocity (NED) and its 1-sigma per axis: zero and init.sigma_velocity_m_s, or the
  // first fixes' velocity for a start in motion (initial_alignment.hpp).
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero(), sigma_v0 = Eigen::Vector3d::Constant(0.5);
  bool start_at_rest = false;  // the first fixes show no motion (initial_position): the start velocity is zero
  double gate_gnss = 0, gate_gnss_h = 0, gate_mag = 0;  // gate_gnss_h: 2 dof (horizontal velocity)
  // Motion aids (motion_aids.hpp): which are on, the still flags and steps, the gates.
  bool zupt_on = false, nhc_on = false, walk_on = false;
  StillDetection still_det;
  std::vector<Step> steps;
  Eigen::Matrix3d C_vb = Eigen::Matrix3d::Identity();  // IMU body -> vehicle frame
  double gate_zupt = 0, gate_zupt_aided = 0, gate_nhc = 0, gate_step = 0;  // gate_zupt_aided: while GNSS aids
  double walk_min_gnss_gap_s = 0;  // steps fused only this long after the last fused GNSS fix (a detected walker)
};

// The IMU rate, the reference location (configured, else the first usable fix), the earth
// models there, the filter parameters and gates, the motion aid detections, and which of the
// magnetometer and GNSS are used; records the reference and the models in `sum` (with a
// warning where one had to be guessed). The leveling and the initial position are the
// alignment's (initial_alignment.hpp).
Setup make_setup(const imunav::Dataset& data, const imunav::Config& config, FuseSummary& sum);

// The still detector (zupt.*) and the step detector (walking.*) over the whole recording.
struct MotionDetections {
  StillDetection still;
  std::vector<Step> steps;
};
MotionDetections detect_motion(const imunav::Config& config, double g0, const Setup& su);

// Motion aids: vehicle and walking modes bring the ZUPT with them (and zupt.enabled alone): the
// still detection and steps they need (taken from `detected` when given, which is then moved
// from; else detected here), the vehicle mounting from vehicle.mount_rpy_deg, the gates.
void enable_motion_aids(const imunav::Config& config, double g0, bool vehicle, bool walking, Setup& su,
                        MotionDetections* detected = nullptr);

}  // namespace imunav::engine
