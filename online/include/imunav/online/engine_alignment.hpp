// The online engine's alignment (engine.hpp, "Phases"): leveling, the magnetometer heading, the
// in-motion GNSS alignment (velocity increments, or the chord of fixes without velocity) and the
// motion leveling of a start in motion; the member functions of Engine that set the initial
// state. Included by engine.hpp; not to be included on its own.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "imunav/online/engine.hpp"

namespace imunav::online {

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::accumulate_level(const Sample& s) {
  level_.add(s.f_b, s.w_b);
  still_.add(s.f_b, s.w_b, g());  // fills the detector's window
  if (level_.size() < std::max(1, static_cast<int>(cfg_.level_window_s * cfg_.imu_rate_hz + T(0.5)))) return;
  const Vec3 f = level_.mean_f(), w = level_.mean_w();
  const bool still = level_.still();
  velocity_known_ = still;
  const T roll = std::atan2(-f.y(), -f.z()), pitch = std::atan2(f.x(), std::hypot(f.y(), f.z()));
  StateVec x = filter_.state();
  fusion::seg<fusion::State::Orientation>(x) = fusion::vec_from_quat<T>(fusion::quat_from_euler<T>(roll, pitch, T(0)));
  fusion::seg<fusion::State::Position>(x).setZero();
  fusion::seg<fusion::State::Velocity>(x).setZero();
  // The gyro bias as one increment at the nominal rate (state.hpp), when the window was still.
  fusion::seg<fusion::State::DeltaAngleBias>(x) = still ? Vec3(w / cfg_.imu_rate_hz) : Vec3::Zero();
  fusion::seg<fusion::State::DeltaVelocityBias>(x).setZero();
  fusion::seg<fusion::State::MagnetometerBias>(x).setZero();
  filter_.set_state(x);
  Cov P = Cov::Zero();
  set_attitude_covariance(P, T(3.14159265358979323846));
  diag<fusion::State::Position>(P, projection_.valid() ? position_sigma(last_fix_) : Vec3::Constant(T(1e4)));
  // Not still: the device may be moving at any speed, which only the fixes will tell.
  diag<fusion::State::Velocity>(
      P, Vec3::Constant(still ? cfg_.sigma_velocity_m_s : std::max(cfg_.sigma_velocity_m_s, kSigmaVelocityMoving)));
  set_bias_priors(P);
  diag<fusion::State::GeomagneticField>(P, Vec3::Constant(cfg_.sigma_field_unknown_uT));
  filter_.set_error_covariance(P);
  // The detector's window holds the leveling's raw rates; from here it takes the rate without
  // the bias state (aids()), and the ZARU measures its mean plus that bias: a window of raw
  // rates would measure the offset twice (a 2.2 deg/s offset became a 4 deg/s bias).
  still_.remove_rate(fusion::seg<fusion::State::DeltaAngleBias>(x) * cfg_.imu_rate_hz);
  if (projection_.valid()) place_at_fix(last_fix_);
  phase_ = Phase::Heading;
  // Auto: the in-motion GNSS alignment when a fix came while leveling, else the magnetometer.
  use_gnss_heading_ = cfg_.heading_source == HeadingSource::Gnss ||
                      (cfg_.heading_source == HeadingSource::Auto && (have_fix_ || !cfg_.use_mag));
  if (!use_gnss_heading_ && have_mag_) align_with_mag(last_mag_b_);
  level_still_ = still;
  motion_seen_ = false;
  if (use_gnss_heading_) motion_level_.start(t_d_);
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::set_attitude_covariance(Cov& P, T sigma_yaw) const {
  const Mat3 R = filter_.orientation().toRotationMatrix();
  const Vec3 var_n(cfg_.sigma_roll_pitch_rad * cfg_.sigma_roll_pitch_rad,
                   cfg_.sigma_roll_pitch_rad * cfg_.sigma_roll_pitch_rad, sigma_yaw * sigma_yaw);
  using O = fusion::State::Orientation;
  P.template middleRows<3>(O::err_idx).setZero();
  P.template middleCols<3>(O::err_idx).setZero();
  fusion::cov<O, O>(P) = R.transpose() * var_n.asDiagonal() * R;
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::set_heading(T yaw_n, T sigma_yaw) {
  StateVec x = filter_.state();
  const Quat q = (Quat(Eigen::AngleAxis<T>(yaw_n, Vec3::UnitZ())) * filter_.orientation()).normalized();
  fusion::seg<fusion::State::Orientation>(x) = fusion::vec_from_quat<T>(q);
  fusion::seg<fusion::State::Velocity>(x) = Eigen::AngleAxis<T>(yaw_n, Vec3::UnitZ()) * filter_.velocity();
  fusion::seg<fusion::State::DeltaVelocityBias>(x).setZero();
  filter_.set_state(x);
  Cov P = filter_.error_covariance();
  set_attitude_covariance(P, sigma_yaw);
  diag<fusion::State::DeltaVelocityBias>(P, Vec3::Constant(cfg_.sigma_accel_bias_m_s2 / cfg_.imu_rate_hz));
  filter_.set_error_covariance(P);
  phase_ = Phase::Navigating;
  output_.mark_dirty();
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::align_with_mag(const Vec3& m_b) {
  // Tilt-compensated field: m_l = R(roll, pitch) m_b, heading = atan2(-m_l,e, m_l,n) + declination.
  const Vec3 m_l = filter_.orientation() * m_b;
  const T declination = cfg_.field_n_uT.squaredNorm() > T(0) ? std::atan2(cfg_.field_n_uT.y(), cfg_.field_n_uT.x()) : T(0);
  const T yaw_now = fusion::euler_from_quat<T>(filter_.orientation()).z();
  set_heading(std::atan2(-m_l.y(), m_l.x()) + declination - yaw_now, cfg_.sigma_yaw_mag_rad);
  init_field(m_b);
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::init_field(const Vec3& m_b) {
  StateVec x = filter_.state();
  Cov P = filter_.error_covariance();
  if (cfg_.field_n_uT.squaredNorm() > T(0)) {
    fusion::seg<fusion::State::GeomagneticField>(x) = cfg_.field_n_uT;
    diag<fusion::State::GeomagneticField>(P, Vec3::Constant(cfg_.sigma_field_uT));
  } else {
    fusion::seg<fusion::State::GeomagneticField>(x) = filter_.orientation() * m_b;
    diag<fusion::State::GeomagneticField>(P, Vec3::Constant(cfg_.sigma_field_unknown_uT));
  }
  filter_.set_state(x);
  filter_.set_error_covariance(P);
  field_known_ = true;
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
bool Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::feed_alignment(const GnssIn<T>& g) {
  const bool vel = std::isfinite(g.v_n.x()) && std::isfinite(g.v_n.y());
  T yaw_fix = std::numeric_limits<T>::quiet_NaN(), sigma_fix = T(0);
  Vec3 v_chord = Vec3::Constant(std::numeric_limits<T>::quiet_NaN());
  T sigma_v_chord = T(0);
  if (vel && motion_level_.active() && level_in_motion(g)) {
    place_at_fix(g);
    if (have_mag_) init_field(last_mag_b_);
    return false;  // the heading is known: fused from here
  }
  if (vel) {
    // Pairs only between fixes that both fed the alignment (the host's Pass::try_align).
    const bool was_moving = moved_;
    if (std::hypot(g.v_n.x(), g.v_n.y()) >= cfg_.course_min_speed_m_s) moved_ = true;
    if (have_prev_fix_ && moved_ && g.t_us - prev_fix_.t_us < kMinPairSpacing_us) {
      follow_fix(g);
      return true;
    }
    if (have_prev_fix_ && was_moving)
      aligner_.add((filter_.velocity() - prev_v_ins_).template head<2>(), (g.v_n - prev_fix_.v_n).template head<2>());
    if (aligner_.pairs() >= 5 && aligner_.excitation() >= cfg_.alignment_min_dv_m_s &&
        aligner_.sigma_yaw() <= cfg_.alignment_max_sigma_yaw_rad) {
      yaw_fix = aligner_.yaw();
      sigma_fix = std::max(aligner_.sigma_yaw(), T(0.0174532925199432958));
    }
  } else if (have_prev_fix_) {
    // Course along the chord from an anchor fix, once it stands well above the fixes' noise.
    // The chord's course is the heading of the axis it runs along (body x, or the vehicle's
    // forward axis: forward_yaw()), so the free-yaw frame is rotated by the course minus that
    // axis's mean yaw in the free frame over the chord's fixes (not its yaw now: the car may
    // have turned since the anchor), and only while that yaw spread little (mean resultant
    // above cos 20 deg); sigma: the chord's noise angle and 3 deg for sideslip and mounting.
    const T yaw_free = forward_yaw();
    if (g.t_us - anchor_.t_us > 30000000) start_chord(prev_fix_, prev_yaw_free_);
    chord_.add(yaw_free);
    const Vec3 d = projection_.to_ned(g.lat_1e7, g.lon_1e7, g.height_m) -
                   projection_.to_ned(anchor_.lat_1e7, anchor_.lon_1e7, anchor_.height_m);
    const T dt = dt_of(g.t_us - anchor_.t_us);
    const T noise = std::hypot(position_sigma(g).x(), position_sigma(anchor_).x());
    const T chord = std::hypot(d.x(), d.y());
    const bool moving = dt > T(0) && chord / dt >= cfg_.course_min_speed_m_s && chord > T(3) * noise;
    if (moving && !velocity_known_) {
      // A start in motion, without GNSS velocity: the free-yaw system has integrated nothing
      // but the accelerations since leveling, and the chord's mean velocity is the best there
      // is (the fixes are followed with it from here); its sigma: the chord's noise over its
      // time and 1 m/s^2 of unmodelled acceleration over half of it.
      moved_ = true;
      v_chord = d / dt;
      sigma_v_chord = std::hypot(noise / dt, T(0.5) * dt);
    }
    if (chord_.resultant() < T(0.94)) {
      start_chord(g, yaw_free);  // turned too much along this chord: start a new one here
    } else if (moving && chord > T(5) * noise) {
      moved_ = true;
      yaw_fix = std::atan2(d.y(), d.x()) - chord_.mean_yaw();
      sigma_fix = std::hypot(noise / chord, T(3 * 0.0174532925199432958));
    }
    prev_yaw_free_ = yaw_free;
  } else {
    prev_yaw_free_ = forward_yaw();
    start_chord(g, prev_yaw_free_);
  }
  prev_fix_ = g;
  have_prev_fix_ = true;
  if (std::isfinite(yaw_fix)) {
    set_heading(yaw_fix, sigma_fix);
    place_at_fix(g);
    if (v_chord.allFinite()) set_velocity(v_chord, sigma_v_chord);
    if (have_mag_) init_field(last_mag_b_);
    return false;
  }
  prev_v_ins_ = filter_.velocity();
  if (moved_) follow_fix(g);
  if (v_chord.allFinite()) set_velocity(v_chord, sigma_v_chord);
  return moved_;
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
bool Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::level_in_motion(const GnssIn<T>& g) {
  const T speed = std::hypot(g.v_n.x(), g.v_n.y());
  if (motion_leveling::fix_moves(speed, velocity_sigma(g), cfg_.course_min_speed_m_s)) motion_seen_ = true;
  motion_level_.add_fix(g.t_us, g.v_n, velocity_sigma(g));
  const bool window_over = motion_level_.span_s() >= T(motion_leveling::kWindow_s) - T(0.05) || motion_level_.full();
  if (!window_over) return false;
  motion_level_.stop();
  if (level_still_ && !motion_seen_) return false;
  typename MotionLeveling<T>::Result r;
  if (!motion_level_.solve(this->g(), cfg_.sigma_accel_bias_m_s2, cfg_.sigma_gyro_bias_rad_s, r)) return false;
  StateVec x = filter_.state();
  const bool heading = r.sigma_yaw <= cfg_.alignment_max_sigma_yaw_rad && r.excitation >= cfg_.alignment_min_dv_m_s;
  // Without the heading the free frame's yaw is kept: the fit's attitude turned by yaw_turn.
  const T yaw_turn = heading ? T(0)
                             : fusion::euler_from_quat<T>(filter_.orientation()).z() -
                                   fusion::euler_from_quat<T>(r.q_nb_now).z();
  const Quat q = heading ? r.q_nb_now : (Quat(Eigen::AngleAxis<T>(yaw_turn, Vec3::UnitZ())) * r.q_nb_now).normalized();
  fusion::seg<fusion::State::Orientation>(x) = fusion::vec_from_quat<T>(q);
  filter_.set_state(x);
  Cov P = filter_.error_covariance();
  set_attitude_covariance(P, T(3.14159265358979323846));
  filter_.set_error_covariance(P);
  output_.mark_dirty();
  ++counts_.motion_leveled;
  if (heading) {
    ++counts_.motion_leveled_heading;
    set_heading(T(0), std::max(r.sigma_yaw, T(0.0174532925199432958)));
    return true;
  }
  // The fit's fixes feed the velocity-increment alignment again, their inertial increments
  // made with the new tilt in the free frame (pairs kMinPairSpacing_s apart, as in
  // feed_alignment): a curve in the window is what the yaw is found from.
  aligner_.clear();
  const Mat3 R_free = Eigen::AngleAxis<T>(yaw_turn, Vec3::UnitZ()).toRotationMatrix() * r.R_nbL;
  const Vec3 g_n(T(0), T(0), this->g());
  for (int i = 1, j = 0; i < motion_level_.fixes(); ++i) {
    if (motion_level_.tau(i) - motion_level_.tau(j) < T(kMinPairSpacing_s)) continue;
    const Vec3 dv_ins = R_free * (motion_level_.alpha(i) - motion_level_.alpha(j)) + g_n * (motion_level_.tau(i) - motion_level_.tau(j));
    aligner_.add(dv_ins.template head<2>(), (motion_level_.dv(i) - motion_level_.dv(j)).template head<2>());
    j = i;
  }
  prev_fix_ = g;
  have_prev_fix_ = true;
  moved_ = true;
  prev_v_ins_ = filter_.velocity();
  return false;
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
T Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::forward_yaw() const {
  const Vec3 u_b = cfg_.vehicle ? Vec3(cfg_.C_vb.transpose().col(0)) : Vec3(Vec3::UnitX());
  const Vec3 u_n = filter_.orientation() * u_b;
  return std::atan2(u_n.y(), u_n.x());
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::set_velocity(const Vec3& v_n, T sigma) {
  StateVec x = filter_.state();
  Cov P = filter_.error_covariance();
  fusion::seg<fusion::State::Velocity>(x) = v_n;
  diag<fusion::State::Velocity>(P, Vec3::Constant(sigma));
  filter_.set_state(x);
  filter_.set_error_covariance(P);
  output_.mark_dirty();
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::start_chord(const GnssIn<T>& g, T yaw_free) {
  anchor_ = g;
  chord_.start(yaw_free);
}

template <typename T, int kImuCapacity, int kMagCapacity, int kGnssCapacity, int kStillCapacity, int kStepCapacity,
          class Layout>
void Engine<T, kImuCapacity, kMagCapacity, kGnssCapacity, kStillCapacity, kStepCapacity, Layout>::follow_fix(const GnssIn<T>& g) {
  const Vec3 v_before = filter_.velocity();
  place_at_fix(g);
  prev_v_ins_ += filter_.velocity() - v_before;
}

}  // namespace imunav::online
