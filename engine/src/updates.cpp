// The measurement and motion-aid updates of a pass: GNSS position and velocity (with the
// divergence reset), magnetometer, ZUPT / ZARU, non-holonomic constraint and steps.
#include "pass.hpp"

#include "imunav/online/still_detector.hpp"

namespace imunav::engine {

using fusion::cov;
using fusion::seg;
namespace State = fusion::State;

namespace {

// While the heading is unknown (the still phase before an in-motion alignment) the updates must
// not turn the free-yaw frame: freeze_yaw() takes the variance and the correlations of the yaw
// component of the attitude error (body axis u = R_nb^T z_n) out of the covariance, thaw_yaw()
// gives its prior variance back after the updates. Always inlined: the compiler's fused
// multiply-adds in var_yaw depend on the code around it, and inline the result is bit for bit
// the one of the code these replace (not inlined, or kept in a struct, its last bit changes).
template <class F>
IMUNAV_INLINE Eigen::Vector3d yaw_axis_b(const F& filter, const NavFrame& nav) {
  return filter.orientation().conjugate() * nav.in(Eigen::Vector3d(Eigen::Vector3d::UnitZ()));
}
// T P T^T with T = I - u u^T on the attitude block: the yaw component's variance and
// correlations taken out.
template <class Cov>
IMUNAV_INLINE Cov without_yaw(const Cov& P, const Eigen::Vector3d& u_yaw) {
  Cov T = Cov::Identity();
  cov<State::Orientation, State::Orientation>(T) -= u_yaw * u_yaw.transpose();
  return T * P * T.transpose();
}

template <class F>
IMUNAV_INLINE void freeze_yaw(F& filter, const NavFrame& nav, double& var_yaw) {
  const Eigen::Vector3d u_yaw = yaw_axis_b(filter, nav);
  const typename F::Covariance& P = filter.error_covariance();
  var_yaw = u_yaw.dot(cov<State::Orientation, State::Orientation>(P) * u_yaw);
  filter.set_error_covariance(without_yaw(P, u_yaw));
}

// The yaw axis is taken again after the updates: they tilted the attitude, and the prior variance
// (up to pi^2) given back along the axis of before would leak var_yaw * tilt^2 into roll and
// pitch at every update. With a stiff filter (small process noise, a precise velocity) that leak
// fed larger tilt corrections and the still phase diverged (roll 80 deg after 20 s at rest).
// What the updates left along the new axis is taken out first, so that the yaw variance is the
// prior's again, uncorrelated.
template <class F>
IMUNAV_INLINE void thaw_yaw(F& filter, const NavFrame& nav, double var_yaw) {
  const Eigen::Vector3d u_yaw = yaw_axis_b(filter, nav);
  typename F::Covariance P = without_yaw(filter.error_covariance(), u_yaw);
  cov<State::Orientation, State::Orientation>(P) += var_yaw * u_yaw * u_yaw.transpose();
  filter.set_error_covariance(P);
}

}  // namespace

template <class L>
Eigen::Matrix3d PassOf<L>::gnss_position_noise(const imunav::GnssSample& g) const {
  const double k = config_.gnss.position_noise_scale * config_.gnss.correlation_noise_scale;
  const double h = h_acc_of(g, config_.gnss) * k, v = v_acc_of(g, config_.gnss) * k;
  return Eigen::Vector3d(h * h, h * h, v * v).asDiagonal();
}

// A receiver reports velocity in the local NED at the fix; the filter's frame is the tangent
// plane at the reference, whose axes turn against the local ones by the distance over the earth
// radius (about 1.6 mrad per 10 km: 0.05 m/s at 30 m/s, a drift the position then follows).
// Horizontal velocity only (vd empty): rotated with vd = 0 (a tilt times vd is negligible).
// The local NED is taken at the filter's position, not at the fix's: a gated fix (an outlier)
// must not change anything.
template <class L>
Eigen::Vector3d PassOf<L>::gnss_velocity_tangent(const imunav::GnssSample& g) const {
  const Eigen::Vector3d v(g.v_ned.x(), g.v_ned.y(), std::isfinite(g.v_ned.z()) ? g.v_ned.z() : 0.0);
  const earth::Geodetic at = su_.frame.to_geodetic(su_.nav.out(filter_.position()));
  return earth::R_ned_ecef(su_.frame.reference()) * (earth::R_ned_ecef(at).transpose() * v);
}

// Divergence reset: position (antenna minus lever arm) and, where the fix has it, velocity
// restart from the fix; their correlations with the other states are dropped.
template <class L>
void PassOf<L>::reset_to_fix(const imunav::GnssSample& g) {
  const Eigen::Vector3d& lever_b = data_.info.gnss_lever_arm_b;
  StateVec x = filter_.state();
  seg<State::Position>(x) = su_.nav.in(Eigen::Vector3d(su_.frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m}) - q_nb_ned() * lever_b));
  if (has_velocity(g)) seg<State::Velocity>(x) = su_.nav.in(gnss_velocity_tangent(g));
  filter_.set_state(x);
  Cov P = filter_.error_covariance();
  const Eigen::Matrix3d P_vv = cov<State::Velocity, State::Velocity>(P);
  for (int idx : {State::Position::err_idx, State::Velocity::err_idx}) {
    P.template middleRows<3>(idx).setZero();
    P.template middleCols<3>(idx).setZero();
  }
  cov<State::Position, State::Position>(P) = su_.nav.in(gnss_position_noise(g));
  const double s_v = gnss_velocity_sigma(g);
  cov<State::Velocity, State::Velocity>(P) = has_velocity(g) ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() * (s_v * s_v))
                                                             : Eigen::Matrix3d(P_vv + Eigen::Matrix3d::Identity());
  filter_.set_error_covariance(P);
  mark_reset();  // the smoother does not carry information across a restart
}

template <class L>
void PassOf<L>::apply_gnss(const imunav::GnssSample& g) {
  const bool vel = has_horizontal_velocity(g);
  if (!config_.gnss.enabled) {
    ++sum_->gnss_position.disabled;
    if (vel) ++sum_->gnss_velocity.disabled;
    return;
  }
  if (!gnss_usable(g, config_.gnss)) {
    ++sum_->gnss_position.below_min_fix;
    if (vel) ++sum_->gnss_velocity.below_min_fix;
    return;
  }
  if (!heading_known_ && try_align(g)) {
    ++sum_->gnss_position.before_alignment;
    if (vel) ++sum_->gnss_velocity.before_alignment;
    return;
  }
  const Eigen::Vector3d& lever_b = data_.info.gnss_lever_arm_b;
  // Without a heading (still phase) the gate is meaningless: fuse ungated, with the yaw frozen.
  const double gate = heading_known_ ? su_.gate_gnss : INFINITY;
  const bool freeze = !heading_known_;
  double var_yaw = 0;
  if (freeze) freeze_yaw(filter_, su_.nav, var_yaw);
  const Eigen::Vector3d z_ned = su_.frame.to_ned({g.lat_deg, g.lon_deg, g.alt_m});
  const Eigen::Vector3d z = su_.nav.in(z_ned);
  if (gnss_probe_ && heading_known_)
    gnss_probe_->push_back({t_cur_, z_ned, v_ned(), gnss_position_noise(g).diagonal().cwiseSqrt()});
  const auto upd = filter_.fuse_gnss_position(z, su_.nav.in(gnss_position_noise(g)), lever_b, gate);
  note(sum_->gnss_position, EventStream::GnssPosition, upd);
  if (upd.accepted()) last_gnss_fused_t_ = t_cur_;
  const fusion::UpdateStatus st = upd.status;
  consecutive_gated_ = st == fusion::UpdateStatus::Gated ? consecutive_gated_ + 1 : 0;
  if (config_.gnss.reset_after_gated > 0 && consecutive_gated_ >= static_cast<std::size_t>(config_.gnss.reset_after_gated)) {
    reset_to_fix(g);
    ++sum_->gnss_position.resets;
    event(EventStream::GnssPosition, EventKind::Reset);
    consecutive_gated_ = 0;
  }
  if (vel) {
    const double s = gnss_velocity_sigma(g);
    const Eigen::Vector3d v_t = gnss_velocity_tangent(g);
    if (velocity_probe_ && heading_known_) velocity_probe_->push_back({t_cur_, v_t.head<2>(), s});
    if (!config_.gnss.use_velocity) {
      ++sum_->gnss_velocity.disabled;
    } else if (has_velocity(g)) {
      note(sum_->gnss_velocity, EventStream::GnssVelocity,
           filter_.fuse_gnss_velocity(su_.nav.in(v_t), Eigen::Matrix3d::Identity() * (s * s), lever_b, gate));
    } else {  // north and east only: the horizontal rows of the velocity model
      const Eigen::Vector3d v_nav = su_.nav.in(Eigen::Vector3d(v_t.x(), v_t.y(), 0.0));
      note(sum_->gnss_velocity, EventStream::GnssVelocity,
           filter_.fuse_gnss_horizontal_velocity(v_nav.head<2>(), Eigen::Matrix2d::Identity() * (s * s), lever_b,
                                                 heading_known_ ? su_.gate_gnss_h : INFINITY));
    }
  }
  if (freeze) thaw_yaw(filter_, su_.nav, var_yaw);
  prev_v_ins_ = v_ned();
}

template <class L>
void PassOf<L>::apply_mag(const imunav::MagSample& m) {
  if (mag_probe_) {
    mag_probe_->push_back({t_cur_, data_.info.R_body_sensor * m.m_s, q_nb_ned(), sigma_yaw(), v_ned().norm(), heading_known_});
    return;
  }
  if (!config_.mag.enabled || !su_.mag_fuse) {  // off by configuration or by the judge
    ++sum_->mag.disabled;
    return;
  }
  if (!heading_known_) {
    ++sum_->mag.before_alignment;
    return;
  }
  // In a span the judge found off the model (spans in time order, samples too).
  const auto& ex = su_.mag_excluded;
  while (mag_span_ < ex.size() && ex[mag_span_][1] <= m.t) ++mag_span_;
  if (mag_span_ < ex.size() && m.t >= ex[mag_span_][0]) {
    ++sum_->mag.excluded;
    return;
  }
  const double s = config_.mag.noise_ut * su_.mag_noise_scale;
  note(sum_->mag, EventStream::Mag, filter_.fuse_mag(data_.info.R_body_sensor * m.m_s, Eigen::Matrix3d::Identity() * (s * s), su_.gate_mag));
}

// Motion aids at IMU sample k (after the propagation to it). Before the heading is known (GNSS
// in-motion alignment still to come) only ZUPT / ZARU run, with the yaw frozen as for GNSS.
template <class L>
void PassOf<L>::apply_aids(std::size_t k) {
  const double t = data_.imu[k].t;
  const double speed = filter_.velocity().norm();
  const bool moving = su_.nhc_on && speed > config_.vehicle.min_speed_m_s;  // vehicle: still needs a stop
  bool still = su_.zupt_on && su_.still_det.still[k] && !moving && speed < config_.zupt.max_speed_m_s;
  // Still only if the window-mean specific force is the gravity the attitude predicts.
  if (still) still = online::force_is_gravity(filter_, su_.still_det.mean_f_b[k], config_.zupt.accel_gravity_tol_m_s2);
  // While GNSS aids (a position fused within zupt.aided_window_s) the velocity is known, and a
  // ZUPT far outside it is motion the detector cannot see: the gate is then the stricter
  // zupt.aided_gate_probability. After a free-inertial stretch the velocity error may be far
  // outside any gate, and zupt.gate_probability (default: none) applies.
  const bool aided = t - last_gnss_fused_t_ < config_.zupt.aided_window_s;
  const double gate = aided ? su_.gate_zupt_aided : su_.gate_zupt;
  // Vehicle mode, and without a platform aid while GNSS aids: the gravity check alone can be
  // fooled. ZUPTs while a vehicle pulls away smoothly tilt the attitude (and the accel bias) until
  // the prediction follows the acceleration. A device at rest does not change its f_b, so once a
  // still period has lasted a detector window its mean specific force is the anchor, and a change
  // beyond vehicle.still_accel_change_m_s2 ends it; before that (a device settling into rest) the
  // anchor follows. The anchor is taken anew once the detector let go. A hand-held device sways
  // at rest, which this would cut into pieces: walking mode, and free-inertial stretches where a
  // ZUPT is all there is, do without (the online engine the same: Engine::checked()).
  const bool checked = su_.nhc_on || (aided && !su_.walk_on);
  if (checked) {
    const Eigen::Vector3d& f_b = su_.still_det.mean_f_b[k];
    if (!still) {
      rest_anchor_set_ = rest_anchor_set_ && su_.still_det.still[k];
    } else if (!rest_anchor_set_) {
      rest_f_b_ = f_b;
      rest_anchor_t_ = t;
      rest_anchor_set_ = true;
    } else if ((f_b - rest_f_b_).norm() >= config_.vehicle.still_accel_change_m_s2) {
      if (t - rest_anchor_t_ < config_.zupt.window_s) {  // a window from the period's start
        rest_f_b_ = f_b;
      } else {
        still = false;
      }
    }
  } else {
    rest_anchor_set_ = false;
  }
  // The same cases: a rolling car's rate is not its gyro bias (the window-mean rate against the
  // bias state, gated as the ZUPT is, tells a creep from a stop).
  if (still && checked) {
    const Eigen::Vector3d r = su_.still_det.mean_w_b[k] / su_.fs - seg<State::DeltaAngleBias>(filter_.state());
    still = online::rate_is_bias(filter_, r, config_.zupt.rate_noise_rad_s / su_.fs, gate);
  }
  if (still && !was_still_) ++sum_->still_periods;
  was_still_ = still;
  if (still && t + 1e-9 >= next_zupt_t_) {
    next_zupt_t_ = t + 1.0 / config_.zupt.update_rate_hz;
    const bool freeze = !heading_known_;  // as in apply_gnss()
    double var_yaw = 0;
    if (freeze) freeze_yaw(filter_, su_.nav, var_yaw);
    const double sv = config_.zupt.velocity_noise_m_s;
    ++sum_->zupt.input;
    const auto u = filter_.fuse_zero_velocity(Eigen::Matrix3d::Identity() * (sv * sv), gate);
    note(sum_->zupt, EventStream::Zupt, u);
    if (u.accepted() && config_.zupt.zaru) {
      const double sr = config_.zupt.rate_noise_rad_s / su_.fs;
      ++sum_->zaru.input;
      note(sum_->zaru, EventStream::Zaru,
           filter_.fuse_zero_angular_rate(su_.still_det.mean_w_b[k] / su_.fs, Eigen::Matrix3d::Identity() * (sr * sr),
                                          su_.gate_zupt));
    }
    if (freeze) thaw_yaw(filter_, su_.nav, var_yaw);
  }
  if (moving && heading_known_ && t + 1e-9 >= next_nhc_t_) {
    const imunav::VehicleConfig& vc = config_.vehicle;
    next_nhc_t_ = t + 1.0 / vc.update_rate_hz;
    // The constraint holds at the rear axle; an IMU a distance l ahead of it moves sideways at
    // w_z l in a turn (v_y = w_z l), l unknown with 1-sigma axle_offset_m: part of the noise.
    const double w_z = (su_.C_vb * (su_.w_b(k) - filter_.gyro_bias())).z();
    const Eigen::Vector2d s(std::hypot(vc.lateral_noise_m_s, w_z * vc.axle_offset_m), vc.vertical_noise_m_s);
    ++sum_->nhc.input;
    note(sum_->nhc, EventStream::Nhc,
         filter_.fuse_nonholonomic(su_.C_vb, Eigen::Matrix2d(s.cwiseAbs2().asDiagonal()), su_.gate_nhc));
  }
  for (; next_step_ < su_.steps.size() && su_.steps[next_step_].k <= k; ++next_step_) {
    const Step& st = su_.steps[next_step_];
    ++sum_->steps.input;
    // A forward axis within ~17 deg of the vertical has no usable heading: counted, not fused.
    const Eigen::Vector3d c = filter_.orientation() * Eigen::Vector3d::UnitX();
    // A detected walker (platform_check.hpp) gets the step update only in a GNSS outage longer
    // than the IMU bridges by itself: before that a step of an uncalibrated length tells the
    // velocity worse than the fixes (or the IMU) do.
    const bool known_better = t - last_gnss_fused_t_ < su_.walk_min_gnss_gap_s;
    if (!heading_known_ || c.head<2>().norm() < 0.3 || known_better) {
      ++sum_->steps.disabled;
      continue;
    }
    const imunav::WalkingConfig& w = config_.walking;
    const Eigen::Vector3d s(w.speed_noise_m_s, w.lateral_noise_m_s, w.vertical_noise_m_s);
    note(sum_->steps, EventStream::Step,
         filter_.fuse_pedestrian_velocity(Eigen::Vector3d(st.speed(), 0, 0), Eigen::Matrix3d(s.cwiseAbs2().asDiagonal()),
                                          su_.gate_step));
  }
}

// The members defined here, for both layouts (the class itself: pass.cpp).
#define IMUNAV_PASS_UPDATES(L)                                                                \
  template Eigen::Matrix3d PassOf<L>::gnss_position_noise(const imunav::GnssSample&) const;   \
  template Eigen::Vector3d PassOf<L>::gnss_velocity_tangent(const imunav::GnssSample&) const; \
  template void PassOf<L>::reset_to_fix(const imunav::GnssSample&);                           \
  template void PassOf<L>::apply_gnss(const imunav::GnssSample&);                             \
  template void PassOf<L>::apply_mag(const imunav::MagSample&);                               \
  template void PassOf<L>::apply_aids(std::size_t);
IMUNAV_PASS_UPDATES(fusion::Marg22)
IMUNAV_PASS_UPDATES(fusion::ScaleFactors)
#undef IMUNAV_PASS_UPDATES

}  // namespace imunav::engine
