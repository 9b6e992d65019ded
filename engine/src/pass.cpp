#include "pass.hpp"

#include <algorithm>

#include "imunav/fusion/covariance_repair.hpp"

namespace imunav::engine {

using fusion::cov;
using fusion::seg;
namespace State = fusion::State;

template <class L>
void PassOf<L>::event(EventStream stream, EventKind kind, double value) {
  if (sum_->events.size() >= kMaxEvents) {
    ++sum_->events_dropped;
    return;
  }
  sum_->events.push_back({t_cur_, stream, kind, value});
}

// A sample at the sensor's range (raw sensor axes) is counted and reported; it is still used.
template <class L>
void PassOf<L>::check_saturation(std::size_t k) {
  const double r = saturation_ratio(data_.imu[k], config_.imu);
  if (!(r >= 1.0)) return;
  ++sum_->imu.saturated;
  event(EventStream::Imu, EventKind::Saturated, r);
}

template <class L>
void PassOf<L>::check_covariance() {
  if (!fusion::covariance_needs_repair(filter_.error_covariance())) return;
  Cov P = filter_.error_covariance();
  if (!fusion::repair_covariance(P)) return;
  ++sum_->filter.covariance_repairs;
  event(EventStream::Filter, EventKind::CovarianceRepair);
  filter_.set_error_covariance(P);
}

template <class L>
void PassOf<L>::initialise(const InitialHeading& h) {
  heading_known_ = h.known;
  const Eigen::Quaterniond q0 = fusion::quat_from_euler(su_.roll, su_.pitch, h.yaw);
  StateVec x0 = filter_.state();
  seg<State::Orientation>(x0) = fusion::vec_from_quat<double>(q0);
  seg<State::Position>(x0) = su_.p0;
  seg<State::Velocity>(x0) = su_.v0;
  seg<State::DeltaAngleBias>(x0) = su_.still.still ? Eigen::Vector3d(su_.still.w_b / su_.fs) : Eigen::Vector3d::Zero();
  seg<State::GeomagneticField>(x0) = sum_->field_ned_ut;
  Cov P0 = Cov::Zero();
  cov<State::Orientation, State::Orientation>(P0) = attitude_covariance(q0, ic_.sigma_roll_pitch_deg * kDeg, h.sigma);
  cov<State::Position, State::Position>(P0) = su_.sigma_p0.cwiseAbs2().asDiagonal();
  cov<State::Velocity, State::Velocity>(P0) = su_.sigma_v0.cwiseAbs2().asDiagonal();
  cov<State::DeltaAngleBias, State::DeltaAngleBias>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_gyro_bias_deg_s * kDeg / su_.fs, 2);
  cov<State::DeltaVelocityBias, State::DeltaVelocityBias>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_accel_bias_m_s2 / su_.fs, 2);
  cov<State::GeomagneticField, State::GeomagneticField>(P0) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_mag_field_ut, 2);
  seg<State::MagnetometerBias>(x0) = su_.mag_bias0;
  cov<State::MagnetometerBias, State::MagnetometerBias>(P0) =
      su_.sigma_mag_bias0.isZero() ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_mag_bias_ut, 2))
                                   : Eigen::Matrix3d(su_.sigma_mag_bias0.cwiseAbs2().asDiagonal());
  if constexpr (L::scale_factors) {  // relative scale errors, zero with the configured 1-sigma
    cov<State::GyroscopeScale, State::GyroscopeScale>(P0) =
        Eigen::Matrix3d::Identity() * std::pow(config_.imu.scale_sigma_gyro, 2);
    cov<State::AccelerometerScale, State::AccelerometerScale>(P0) =
        Eigen::Matrix3d::Identity() * std::pow(config_.imu.scale_sigma_accel, 2);
  }
  // Built in NED above; into the filter's navigation frame.
  const NavFrame& nav = su_.nav;
  seg<State::Orientation>(x0) = fusion::vec_from_quat<double>(nav.in(q0));
  seg<State::Position>(x0) = nav.in(Eigen::Vector3d(seg<State::Position>(x0)));
  seg<State::Velocity>(x0) = nav.in(Eigen::Vector3d(seg<State::Velocity>(x0)));
  seg<State::GeomagneticField>(x0) = nav.in(Eigen::Vector3d(seg<State::GeomagneticField>(x0)));
  cov<State::Position, State::Position>(P0) = nav.in(Eigen::Matrix3d(cov<State::Position, State::Position>(P0)));
  cov<State::Velocity, State::Velocity>(P0) = nav.in(Eigen::Matrix3d(cov<State::Velocity, State::Velocity>(P0)));
  filter_.set_state(x0);
  filter_.set_error_covariance(P0);
}

template <class L>
void PassOf<L>::predict(std::size_t k, double dt) {
  // The last node had nothing applied since its prediction (not the segment's start node, no
  // row, no reset, the state and covariance bit for bit the predicted ones): this sub-step
  // extends its interval. Its x_post / P_post are written by the next close_record().
  const bool extend = rec_ && merge_ && rec_->size() > 1 && !rec_->back().output && !rec_->back().reset &&
                      rec_->back().x_pred == filter_.state() && rec_->back().P_pred == filter_.error_covariance();
  if (!extend) close_record();
  const Eigen::Vector3d v_before = inertial_probe_ ? v_ned() : Eigen::Vector3d::Zero();
  filter_.predict(su_.f_b(k), su_.w_b(k), dt);
  if (inertial_probe_) V_inertial_ += v_ned() - v_before;
  if (rec_) {
    if (!extend) rec_->emplace_back();  // G = identity
    Node& n = rec_->back();
    if constexpr (L::scale_factors)
      fusion::compose_transition(n.G, filter_.last_transition(), filter_.last_scale_transition());
    else
      fusion::compose_transition(n.G, filter_.last_transition());
    n.x_pred = filter_.state();
    n.P_pred = filter_.error_covariance();
  }
}

template <class L>
void PassOf<L>::emit(std::size_t k) {
  const double t = data_.imu[k].t;
  if (!epochs_.wanted(k)) return;
  if (rec_ && !rec_->empty()) {
    rec_->back().output = true;
    rec_->back().t = t;
  }
  if (sink_ && *sink_) (*sink_)(make_row(t, filter_.marg_state(), fusion::marg_covariance<double>(filter_.error_covariance()), su_.fs, su_.nav, su_.frame));
  ++sum_->output_rows;
}

// The 1-sigma of the attitude error about the navigation frame's vertical (body axis u = R_nb^T z_n).
template <class L>
double PassOf<L>::sigma_yaw() const {
  const Eigen::Vector3d u = filter_.orientation().conjugate() * su_.nav.in(Eigen::Vector3d(Eigen::Vector3d::UnitZ()));
  return std::sqrt(u.dot(cov<State::Orientation, State::Orientation>(filter_.error_covariance()) * u));
}

template <class L>
void PassOf<L>::probe_track(double t) {
  if (t + 1e-9 < next_track_t_) return;
  next_track_t_ = t + kTrackProbeInterval_s;
  const Eigen::Matrix3d P_vv = P_vv_ned();
  track_probe_->push_back({t, q_nb_ned(), v_ned(), sigma_yaw(), heading_known_, std::sqrt(0.5 * (P_vv(0, 0) + P_vv(1, 1))),
                           std::sqrt(P_vv(2, 2))});
}

template <class L>
void PassOf<L>::begin(const InitialHeading& h, const RowSink* sink) {
  start_heading_ = h;
  sink_ = sink;
  initialise(h);
  t0_ = t_cur_ = data_.imu.front().t;
  epochs_ = OutputEpochs(config_.output, data_.imu);
  mag_span_ = 0;
  // Measurements before the first IMU sample are counted, not used.
  for (; im_ < data_.mag.size() && data_.mag[im_].t < t0_; ++im_) ++sum_->mag.outside_imu;
  for (; ig_ < data_.gnss.size() && data_.gnss[ig_].t < t0_; ++ig_) {
    ++sum_->gnss_position.outside_imu;
    if (has_horizontal_velocity(data_.gnss[ig_])) ++sum_->gnss_velocity.outside_imu;
  }
  check_saturation(0);
  emit(0);
  sum_->imu.used = 1;
}

template <class L>
bool PassOf<L>::step(std::size_t k) {
  const std::vector<imunav::ImuSample>& imu = data_.imu;
  const double tk = imu[k].t;
  const double gap = tk - imu[k - 1].t;
  if (gap > 1.5 * su_.nominal_dt) {
    ++sum_->imu.gaps;
    event(EventStream::Imu, EventKind::ImuGap, gap);  // at t_k-1, where the gap starts
    if (gap > sum_->imu.max_gap_s) {
      sum_->imu.max_gap_s = gap;
      sum_->imu.max_gap_at_t = imu[k - 1].t;
    }
  }
  bool aligned = false;
  // Measurements inside (t_k-1, t_k]: propagate to each, update, continue with the same sample.
  // Stamps within kSameInstant after t_k count as at t_k (a stamp computed as t + a - a can
  // land one rounding step either side of the IMU stamp it equals): the row emitted at t_k
  // then includes the update whichever way the rounding went.
  constexpr double kSameInstant = 1e-9;  // s
  while (true) {
    const double t_mag = im_ < data_.mag.size() ? data_.mag[im_].t : INFINITY;
    const double t_gnss = ig_ < data_.gnss.size() ? data_.gnss[ig_].t : INFINITY;
    const double t_meas = std::min(t_mag, t_gnss);
    if (t_meas > tk + kSameInstant) break;
    if (t_meas > t_cur_) {
      predict(k, t_meas - t_cur_);
      t_cur_ = t_meas;
    }
    if (t_gnss <= t_mag) {
      aligned_now_ = false;
      apply_gnss(data_.gnss[ig_++]);
      aligned = aligned || aligned_now_;
    } else {
      apply_mag(data_.mag[im_++]);
    }
  }
  if (tk > t_cur_) {
    predict(k, tk - t_cur_);
    t_cur_ = tk;
  }
  apply_aids(k);
  if (track_probe_) probe_track(tk);
  if (inertial_probe_) inertial_probe_->push_back({tk, V_inertial_});
  check_saturation(k);
  ++sum_->imu.used;
  emit(k);
  return aligned;
}

template <class L>
void PassOf<L>::finish() {
  close_record();
  sum_->mag.outside_imu += data_.mag.size() - im_;
  for (; ig_ < data_.gnss.size(); ++ig_) {
    ++sum_->gnss_position.outside_imu;
    if (has_horizontal_velocity(data_.gnss[ig_])) ++sum_->gnss_velocity.outside_imu;
  }
  if (!heading_known_)
    sum_->warnings.push_back("the heading never became known (not enough motion for the GNSS alignment)");
}

template <class L>
AlignmentResult PassOf<L>::run(const InitialHeading& h, const RowSink* sink, const Progress& progress, bool stop_at_alignment) {
  begin(h, sink);
  const std::size_t n = data_.imu.size();
  const std::size_t progress_step = std::max<std::size_t>(1, n / 100);
  for (std::size_t k = 1; k < n; ++k) {
    if (step(k) && stop_at_alignment) return alignment_result();
    if (progress && k % progress_step == 0) progress(static_cast<double>(k) / static_cast<double>(n));
  }
  finish();
  return {};
}

template class PassOf<fusion::Marg22>;
template class PassOf<fusion::ScaleFactors>;

}  // namespace imunav::engine
