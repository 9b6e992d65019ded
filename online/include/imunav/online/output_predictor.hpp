// The online engine's output predictor (engine.hpp): the delayed filter's state carried forward
// to the newest IMU sample. A fix, a reset or a heading change marks it dirty: it is then
// re-propagated from the filter's state over the samples still in the horizon (exact). Small
// corrections (magnetometer, ZUPT / ZARU, vehicle, steps) reach it as the correction itself, to
// first order (the horizon's propagation leaves an error as it is, except that a velocity
// correction moves the position by dv times the horizon), with an exact re-propagation at least
// every `resync_s` while they come: 100 Hz magnetometer updates each re-propagating 100 samples
// cost three times the filter itself on the Cortex-M4.
#pragma once

#include <cstdint>

#include "imunav/fusion/filter.hpp"
#include "imunav/online/engine_types.hpp"
#include "imunav/online/local_projection.hpp"

namespace imunav::online {

template <typename T, class Layout>
class OutputPredictor {
 public:
  using StateVec = fusion::NominalVectorOf<T, Layout>;
  using ErrVec = fusion::ErrorVectorOf<T, Layout>;

  void reset(const StateVec& x) {
    out_ = Output<T>();
    x_ = x;
    t_us_ = 0;
    valid_ = dirty_ = nudged_ = false;
    pending_dx_.setZero();
    last_resync_us_ = 0;
  }
  // The filter's state moved by more than a small correction: re-propagate at the next update.
  void mark_dirty() { dirty_ = true; }
  // A small correction of the filter's state, from x_before to x_after, carried to the output.
  void add_correction(const StateVec& x_after, const StateVec& x_before) {
    pending_dx_ += fusion::state_difference<T>(x_after, x_before);
    nudged_ = true;
  }

  // The output at the newest sample. `horizon` holds the samples the filter (at t_filter_us) has
  // not reached yet, oldest first (each with t_us, f_b, w_b); fs the nominal IMU rate.
  template <class Filter, class Horizon, class Sample>
  void update(const Sample& newest, Phase phase, const Filter& filter, const Horizon& horizon,
              std::int64_t t_filter_us, T fs, T resync_s, const LocalProjection<T>& projection) {
    out_.t_us = newest.t_us;
    out_.phase = phase;
    out_.datum_valid = projection.valid();
    if (phase == Phase::Leveling) return;
    const fusion::Gravity<T>& grav = filter.params().gravity;
    const bool resync = nudged_ && seconds<T>(newest.t_us - last_resync_us_) >= resync_s;
    if (dirty_ || !valid_ || resync) {
      x_ = filter.state();
      std::int64_t t = t_filter_us;
      for (int i = 0; i < horizon.size(); ++i) {
        const Sample& s = horizon[i];
        if (s.t_us > t) propagate(s.f_b, s.w_b, seconds<T>(s.t_us - t), fs, grav);
        t = s.t_us;
      }
      dirty_ = nudged_ = false;
      pending_dx_.setZero();
      valid_ = true;
      last_resync_us_ = newest.t_us;
    } else if (horizon.empty()) {
      x_ = filter.state();
      nudged_ = false;
      pending_dx_.setZero();
    } else {
      if (nudged_) {
        fusion::err<fusion::State::Position>(pending_dx_) +=
            fusion::err<fusion::State::Velocity>(pending_dx_) * seconds<T>(t_us_ - t_filter_us);
        fusion::inject_error<T>(x_, pending_dx_);
        pending_dx_.setZero();
        nudged_ = false;
      }
      if (newest.t_us > t_us_) propagate(newest.f_b, newest.w_b, seconds<T>(newest.t_us - t_us_), fs, grav);
    }
    t_us_ = newest.t_us;
    out_.p_n = fusion::seg<fusion::State::Position>(x_);
    out_.v_n = fusion::seg<fusion::State::Velocity>(x_);
    if (projection.valid()) out_.v_n = projection.local_velocity(out_.p_n, out_.v_n);  // the state's is the grid's
    out_.q_nb = fusion::quat_from_vec<T>(fusion::seg<fusion::State::Orientation>(x_));
    if (projection.valid()) projection.from_ned(out_.p_n, out_.lat_1e7, out_.lon_1e7, out_.height_m);
    const auto& P = filter.error_covariance();
    out_.sigma_p_n = fusion::cov<fusion::State::Position, fusion::State::Position>(P).diagonal().cwiseSqrt();
    out_.sigma_v_n = fusion::cov<fusion::State::Velocity, fusion::State::Velocity>(P).diagonal().cwiseSqrt();
    const fusion::Mat3<T> R = out_.q_nb.toRotationMatrix();
    out_.sigma_att_n =
        (R * fusion::cov<fusion::State::Orientation, fusion::State::Orientation>(P) * R.transpose()).diagonal().cwiseSqrt();
    if (phase == Phase::Heading) out_.sigma_att_n.z() = T(3.14159265358979323846);  // not known yet
  }

  const Output<T>& output() const { return out_; }

 private:
  // The strapdown step over one sample (the layout's: scale errors corrected).
  void propagate(const fusion::Vec3<T>& f_b, const fusion::Vec3<T>& w_b, T dt, T fs, const fusion::Gravity<T>& grav) {
    if constexpr (Layout::scale_factors)
      fusion::propagate_nominal_scaled(x_, f_b, w_b, dt, fs, grav, scratch_);
    else
      fusion::propagate_nominal(x_, f_b, w_b, dt, fs, grav, scratch_);
  }

  Output<T> out_;
  StateVec x_;
  std::int64_t t_us_ = 0;
  bool valid_ = false, dirty_ = false, nudged_ = false;
  ErrVec pending_dx_ = ErrVec::Zero();
  std::int64_t last_resync_us_ = 0;
  fusion::Transition<T> scratch_{};
};

}  // namespace imunav::online
