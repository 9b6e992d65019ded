// The online engine: what firmware calls as samples arrive. IMU, magnetometer and GNSS samples
// are pushed with their own time stamps (microseconds on one clock); the engine levels, finds
// the heading, fuses every measurement at its own time inside a delayed horizon, gates, counts
// and recovers, runs the still (ZUPT) and vehicle aids, and predicts the output forward to the
// newest IMU sample. No heap, no exceptions, no I/O; capacities are template constants, so the
// same code runs in float on a Cortex-M4 and in double on a host. A C API is in imunav_online.h.
//
// Delayed horizon (as PX4's EKF2): IMU samples wait in a ring until they are `horizon_s` older
// than the newest one (or the ring is full); then the filter (fusion::ErrorStateFilter) is
// propagated over the oldest one, splitting the sample's interval at every measurement time in
// it (a sample at t_k holds its rate and specific force over (t_k-1, t_k]) and updating there.
// A measurement that arrives older than the filter's time is too late for it: counted, not used.
// Output: carried on to the newest sample by output_predictor.hpp (exact after a fix or a
// reset, small corrections as themselves).
//
// Phases:
//   Leveling    roll, pitch (and the gyro bias when still) from the mean of the first
//               `level_window_s`; the first GNSS fix sets the datum of the navigation frame
//               (local_projection.hpp: north/east arc lengths and down from the datum). When
//               the fixes of the next seconds carry a velocity and show motion (or the window
//               was not still), roll and pitch are made again from them (motion_leveling.hpp),
//               and the heading too when their velocity changes tell it.
//   Heading     magnetometer heading (tilt compensated; the declination of field_n_uT), or the
//               in-motion GNSS alignment (yaw_alignment.hpp: velocity increments of the free-yaw
//               system against the fixes'; without GNSS velocity the course of a chord of fixes,
//               along body x, or the vehicle's forward axis with the vehicle aid). Still, fixes
//               are fused (the yaw does not matter at rest); moving, they only feed the fit
//               until it is good enough.
//   Navigating  everything fused; `reset_after_gated` position fixes gated in a row reset the
//               position (and velocity) to the fix.
// A warm start (seed, seed_pose: the state at the first sample known) begins in Navigating.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "imunav/fusion/covariance_repair.hpp"
#include "imunav/fusion/filter.hpp"
#include "imunav/online/buffers.hpp"
#include "imunav/online/engine_types.hpp"
#include "imunav/online/local_projection.hpp"
#include "imunav/online/mag_judge.hpp"
#include "imunav/online/motion_leveling.hpp"
#include "imunav/online/output_predictor.hpp"
#include "imunav/online/yaw_alignment.hpp"

namespace imunav::online {

// Capacities: the IMU ring holds the horizon (rate x horizon_s samples, 100 at 400 Hz and 0.25 s);
// each measurement queue what arrives within the horizon (25 magnetometer samples at 100 Hz).
// What does not fit is counted (SensorCounts::dropped), never silently lost.
// Layout: the filter's states (fusion/state.hpp): Marg22, or ScaleFactors to estimate the IMU's
// scale-factor errors as well (Config::sigma_gyro_scale, sigma_accel_scale, scale_noise).
template <typename T, int kImuCapacity = 128, int kMagCapacity = 32, int kGnssCapacity = 8, int kStillCapacity = 256,
          int kStepCapacity = 512, class Layout = fusion::Marg22>
class Engine {
 public:
  using Vec3 = fusion::Vec3<T>;
  using Mat3 = fusion::Mat3<T>;
  using Quat = fusion::Quat<T>;
  using Filter = fusion::ErrorStateFilter<T, Layout>;
  using StateVec = typename Filter::StateVector;
  using Cov = typename Filter::Covariance;

  explicit Engine(const Config<T>& c = Config<T>()) { configure(c); }

  // Applies a configuration and restarts (everything pushed so far is forgotten).
  void configure(const Config<T>& c) {
    cfg_ = c;
    fusion::FilterParams<T> p;
    p.imu_sample_rate_hz = c.imu_rate_hz;
    p.noise = c.noise;
    p.scale_noise = c.scale_noise;
    filter_.set_params(p);
    // Through int32 (a horizon below 35 min): float -> int64 would pull in libgcc's double helpers.
    horizon_us_ = static_cast<std::int32_t>(c.horizon_s * T(1e6));
    const int window = static_cast<int>(c.zupt_window_s * c.imu_rate_hz + T(0.5));
    still_.configure(window, c.still);
    steps_.configure(c.imu_rate_hz, c.steps);
    zupt_every_ = every(c.zupt_rate_hz);
    vehicle_every_ = every(c.vehicle_rate_hz);
    restart();
  }
  // Forgets everything pushed so far, the datum too (and with it the gravity there).
  void restart() {
    filter_.reset();
    fusion::FilterParams<T> p = filter_.params();
    p.gravity = fusion::Gravity<T>();
    p.gravity.g0_n = Vec3(T(0), T(0), cfg_.gravity_m_s2);
    filter_.set_params(p);
    imu_.clear();
    mag_.clear();
    gnss_.clear();
    still_.clear();
    steps_.clear();
    last_fused_fix_us_ = 0;
    projection_ = LocalProjection<T>();
    counts_ = Counts();
    phase_ = Phase::Leveling;
    started_ = false;
    t_d_ = 0;
    level_.clear();
    have_mag_ = have_fix_ = false;
    mag_judge_ = MagJudge<T>();
    field_known_ = false;
    gated_in_row_ = 0;
    since_zupt_ = since_vehicle_ = 0;
    was_at_rest_ = false;
    aligner_.clear();
    moved_ = have_prev_fix_ = velocity_known_ = false;
    output_.reset(filter_.state());
    have_newest_ = false;
    newest_t_ = 0;
  }

  // ---- Input -------------------------------------------------------------------------------
  PushStatus push_imu(const ImuIn<T>& s) {
    return push_imu(s, [] {});
  }
  // The same; on_step() after each IMU sample the delayed filter has propagated over (and the
  // measurements before it), with filter() and filter_time_us() at that sample: the host's rows
  // at the filter's own time.
  template <class OnStep>
  PushStatus push_imu(const ImuIn<T>& s, OnStep&& on_step) {
    ++counts_.imu.received;
    if (!s.f_s.allFinite() || !s.w_s.allFinite() || (have_newest_ && s.t_us <= newest_t_)) {
      ++counts_.imu.refused;
      return PushStatus::Refused;
    }
    Sample b{s.t_us, cfg_.R_bs * s.f_s, cfg_.R_bs * s.w_s};
    imu_.push(b);  // the ring is never full here: process() below keeps a slot free
    have_newest_ = true;
    newest_t_ = s.t_us;
    process(on_step);
    if (cfg_.keep_output)
      output_.update(b, phase_, filter_, imu_, t_d_, cfg_.imu_rate_hz, cfg_.output_resync_s, projection_);
    return PushStatus::Queued;
  }
  PushStatus push_mag(const MagIn<T>& s) {
    ++counts_.mag.received;
    if (!s.m_s.allFinite()) return refuse(counts_.mag);
    if (started_ && s.t_us <= t_d_) return late(counts_.mag);
    return queued(mag_.insert(MagItem{s.t_us, cfg_.R_bs_mag * s.m_s}), counts_.mag);
  }
  PushStatus push_gnss(const GnssIn<T>& s) {
    ++counts_.gnss_position.received;
    if (!std::isfinite(s.height_m)) return refuse(counts_.gnss_position);
    if (started_ && s.t_us <= t_d_) return late(counts_.gnss_position);
    return queued(gnss_.insert(s), counts_.gnss_position);
  }

  // ---- A known start ------------------------------------------------------------------------
  // A warm start: the state at the first IMU sample is known (from a post-processed run of the
  // same recording, the previous run, another system), and leveling and the heading search are
  // skipped. x and P in the engine's layout, navigation frame NED about the datum (lat, lon,
  // height above the ellipsoid), from which x's position is measured; `field_known`: x's
  // geomagnetic field is the site's (else the first magnetometer sample sets it). The first IMU
  // sample pushed must be the one at t_us. Call after configure() and before any push; false
  // (nothing changed) otherwise or for a non-finite x or P.
  bool seed(std::int64_t t_us, std::int32_t lat_1e7, std::int32_t lon_1e7, T height_m, const StateVec& x, const Cov& P,
            bool field_known) {
    if (!std::isfinite(height_m) || !can_seed(x, P)) return false;
    projection_.set_datum(lat_1e7, lon_1e7, height_m);
    fusion::FilterParams<T> p = filter_.params();
    p.gravity = projection_.gravity();
    filter_.set_params(p);
    return start_from(t_us, x, P, field_known);
  }
  // The same where no position is known (no fix yet, none expected): x's position is relative to
  // the start until a fix sets the datum (as after leveling).
  bool seed(std::int64_t t_us, const StateVec& x, const Cov& P, bool field_known) {
    return can_seed(x, P) && start_from(t_us, x, P, field_known);
  }

  // The same from a pose (Pose): the gyro bias's, accelerometer bias's and magnetometer bias's
  // priors as after leveling, the field the configured field_n_uT (else set by the first
  // magnetometer sample).
  bool seed_pose(const Pose<T>& s) {
    if (!(s.sigma_att_n_rad.minCoeff() > T(0) && s.sigma_v_m_s > T(0) && s.sigma_p_m > T(0))) return false;
    StateVec x = StateVec::Zero();
    fusion::seg<fusion::State::Orientation>(x) = fusion::vec_from_quat<T>(s.q_nb.normalized());
    fusion::seg<fusion::State::Velocity>(x) = s.v_n;
    fusion::seg<fusion::State::DeltaAngleBias>(x) = s.gyro_bias_rad_s / cfg_.imu_rate_hz;
    const bool field = cfg_.field_n_uT.squaredNorm() > T(0);
    if (field) fusion::seg<fusion::State::GeomagneticField>(x) = cfg_.field_n_uT;
    Cov P = Cov::Zero();
    const Mat3 R = s.q_nb.normalized().toRotationMatrix();
    fusion::cov<fusion::State::Orientation, fusion::State::Orientation>(P) =
        R.transpose() * s.sigma_att_n_rad.cwiseAbs2().asDiagonal() * R;  // nav-axis sigmas, body-frame error
    diag<fusion::State::Position>(P, Vec3::Constant(s.sigma_p_m));
    diag<fusion::State::Velocity>(P, Vec3::Constant(s.sigma_v_m_s));
    set_bias_priors(P);
    diag<fusion::State::GeomagneticField>(P, Vec3::Constant(field ? cfg_.sigma_field_uT : cfg_.sigma_field_unknown_uT));
    return seed(s.t_us, s.lat_1e7, s.lon_1e7, s.height_m, x, P, field);
  }

  // The end of a recording (nothing more will arrive): propagates the delayed filter over the
  // oldest IMU sample still waiting in the horizon, and the measurements before it; false when
  // none waits. The output is not carried on.
  bool drain_one() {
    if (imu_.empty()) return false;
    const Sample s = imu_.front();
    imu_.pop();
    step(s);
    return true;
  }

  // ---- Output ------------------------------------------------------------------------------
  const Output<T>& output() const { return output_.output(); }
  Phase phase() const { return phase_; }
  const Counts& counts() const { return counts_; }
  // Measurements queued for times the filter has not reached yet (at the end of a recording:
  // pushed, never used).
  int pending_mag() const { return mag_.size(); }
  int pending_gnss() const { return gnss_.size(); }
  const Filter& filter() const { return filter_; }  // the delayed filter
  std::int64_t filter_time_us() const { return t_d_; }
  const LocalProjection<T>& projection() const { return projection_; }
  const Config<T>& config() const { return cfg_; }
  // Every update, position reset and covariance repair from now on is told to f(context, note)
  // (engine_types.hpp: Note); null: none. Kept across configure() and restart().
  void set_observer(Observer<T> f, void* context) {
    observer_ = f;
    observer_context_ = context;
  }

 private:
  struct Sample {
    std::int64_t t_us;
    Vec3 f_b, w_b;
  };
  struct MagItem {
    std::int64_t t_us;
    Vec3 m_b;
  };

  int every(T rate_hz) const {
    return rate_hz > T(0) ? std::max(1, static_cast<int>(cfg_.imu_rate_hz / rate_hz + T(0.5))) : 0;
  }
  static PushStatus refuse(SensorCounts& c) {
    ++c.refused;
    return PushStatus::Refused;
  }
  static PushStatus late(SensorCounts& c) {
    ++c.late;
    return PushStatus::Late;
  }
  static PushStatus queued(bool kept_all, SensorCounts& c) {
    if (kept_all) return PushStatus::Queued;
    ++c.dropped;
    return PushStatus::Dropped;
  }
  static T dt_of(std::int64_t dt_us) { return seconds<T>(dt_us); }
  T g() const { return filter_.params().gravity.g0_n.z(); }

  // Propagates the delayed filter over every sample older than the horizon (and over the
  // oldest while the ring is full, so that a push always finds a free slot).
  template <class OnStep>
  void process(OnStep&& on_step) {
    while (!imu_.empty() && (imu_.back().t_us - imu_.front().t_us >= horizon_us_ || imu_.full())) {
      const Sample s = imu_.front();
      imu_.pop();
      step(s);
      on_step();
    }
  }

  // One IMU sample at the filter's time: the measurements inside its interval at their times.
  void step(const Sample& s) {
    ++counts_.imu_processed;
    if (!started_) {
      started_ = true;
      t_d_ = s.t_us;
      discard_before(s.t_us);
      accumulate_level(s);
      return;
    }
    if (T(s.t_us - t_d_) > T(1.5e6) / cfg_.imu_rate_hz) {  // t_d_: the previous sample's time
      ++counts_.imu_gaps;
      Note<T> n{t_d_, NoteKind::ImuGap, NoteStream::Imu};
      n.value = seconds<T>(s.t_us - t_d_);
      tell(n);
    }
    for (;;) {
      const bool m = !mag_.empty() && mag_.front().t_us <= s.t_us;
      const bool gn = !gnss_.empty() && gnss_.front().t_us <= s.t_us;
      if (!m && !gn) break;
      const bool take_gnss = gn && (!m || gnss_.front().t_us <= mag_.front().t_us);
      const std::int64_t t = take_gnss ? gnss_.front().t_us : mag_.front().t_us;
      predict(s, t);
      if (take_gnss) {
        const GnssIn<T> fix = gnss_.front();
        gnss_.pop();
        on_gnss(fix);
      } else {
        const MagItem mg = mag_.front();
        mag_.pop();
        on_mag(mg);
      }
    }
    predict(s, s.t_us);
    if (phase_ == Phase::Leveling) accumulate_level(s);
    else aids(s);
    if (phase_ == Phase::Heading && motion_level_.active()) {
      const Vec3 w = s.w_b - fusion::seg<fusion::State::DeltaAngleBias>(filter_.state()) * cfg_.imu_rate_hz;
      motion_level_.add_imu(s.f_b, w, s.t_us);
    }
  }

  // Measurements at or before the filter's first time cannot be used.
  void discard_before(std::int64_t t) {
    while (!mag_.empty() && mag_.front().t_us < t) {
      mag_.pop();
      ++counts_.mag.dropped;
    }
    while (!gnss_.empty() && gnss_.front().t_us < t) {
      remember_fix(gnss_.front());
      gnss_.pop();
      ++counts_.gnss_position.dropped;
    }
  }

  void predict(const Sample& s, std::int64_t t) {
    if (t > t_d_ && phase_ != Phase::Leveling) filter_.predict(s.f_b, s.w_b, dt_of(t - t_d_));
    if (t > t_d_) t_d_ = t;
  }

  // ---- Alignment ---------------------------------------------------------------------------
  // Defined in engine_alignment.hpp.
  // The initial velocity's 1-sigma after a leveling window that was not still, m/s (a car's speed).
  static constexpr T kSigmaVelocityMoving = T(10);

  void accumulate_level(const Sample& s);

  // seed(): whether the engine may still be seeded (nothing pushed, x and P finite), and the start.
  bool can_seed(const StateVec& x, const Cov& P) const {
    return !started_ && !have_newest_ && mag_.empty() && gnss_.empty() && x.allFinite() && P.allFinite();
  }
  bool start_from(std::int64_t t_us, const StateVec& x, const Cov& P, bool field_known) {
    filter_.set_state(x);
    filter_.set_error_covariance(P);
    started_ = true;
    t_d_ = t_us;
    phase_ = Phase::Navigating;
    field_known_ = field_known;
    velocity_known_ = true;
    output_.reset(filter_.state());
    output_.mark_dirty();
    return true;
  }
  void set_attitude_covariance(Cov& P, T sigma_yaw) const;
  // The priors of the sensor errors a start does not measure: the gyro and accelerometer biases,
  // the magnetometer bias and (with that layout) the scale factors.
  void set_bias_priors(Cov& P) const {
    const T fs = cfg_.imu_rate_hz;
    diag<fusion::State::DeltaAngleBias>(P, Vec3::Constant(cfg_.sigma_gyro_bias_rad_s / fs));
    diag<fusion::State::DeltaVelocityBias>(P, Vec3::Constant(cfg_.sigma_accel_bias_m_s2 / fs));
    diag<fusion::State::MagnetometerBias>(P, Vec3::Constant(cfg_.sigma_mag_bias_uT));
    if constexpr (Layout::scale_factors) {
      diag<fusion::State::GyroscopeScale>(P, Vec3::Constant(cfg_.sigma_gyro_scale));
      diag<fusion::State::AccelerometerScale>(P, Vec3::Constant(cfg_.sigma_accel_scale));
    }
  }
  template <class B>
  static void diag(Cov& P, const Vec3& sigma) {
    P.template middleRows<B::err_dim>(B::err_idx).setZero();
    P.template middleCols<B::err_dim>(B::err_idx).setZero();
    fusion::cov<B, B>(P).diagonal() = sigma.cwiseProduct(sigma);
  }

  // Rotates the free-yaw attitude by yaw_n about the navigation down axis; the velocity,
  // accelerometer bias and (unless given) the field were integrated in the wrong frame.
  void set_heading(T yaw_n, T sigma_yaw);

  void align_with_mag(const Vec3& m_b);
  void init_field(const Vec3& m_b);

  // In-motion alignment (the host's Pass::try_align). Returns true when the fix must not be fused.
  bool feed_alignment(const GnssIn<T>& g);
  // The motion leveling (motion_leveling.hpp) over the fixes with velocity of the first
  // motion_leveling::kWindow_s after leveling; at its end, if the fixes moved (or the leveling
  // window was not still) and the fit holds, the attitude is replaced: whole when the fit's yaw
  // is good enough for the alignment (true: the heading is known), else roll and pitch only (the
  // yaw stays the free frame's, and the velocity-increment fit starts again with the new tilt).
  bool level_in_motion(const GnssIn<T>& g);

  // The yaw (navigation frame) of the axis a chord of fixes runs along: body x, or with the
  // vehicle aid the vehicle's forward axis, C_vb^T e_x in the body (the aid's mounting).
  T forward_yaw() const;
  void set_velocity(const Vec3& v_n, T sigma);
  void start_chord(const GnssIn<T>& g, T yaw_free);
  // Moving with an unknown heading the fix is not fused, but the position and velocity are put
  // there, so that the output follows the fixes; the jump is taken out of the velocity the next
  // increment is measured from, which stays the free-yaw system's own.
  void follow_fix(const GnssIn<T>& g);

  // ---- Measurements ------------------------------------------------------------------------
  void remember_fix(const GnssIn<T>& g) {
    if (!projection_.valid()) projection_.set_datum(g.lat_1e7, g.lon_1e7, g.height_m);
    fusion::FilterParams<T> p = filter_.params();
    p.gravity = projection_.gravity();
    filter_.set_params(p);
    last_fix_ = g;
    have_fix_ = true;
  }
  Vec3 position_sigma(const GnssIn<T>& g) const {
    const T h = g.h_acc_m > T(0) ? g.h_acc_m : cfg_.default_h_acc_m;
    const T v = g.v_acc_m > T(0) ? g.v_acc_m : cfg_.default_v_acc_m;
    return Vec3(h, h, v) * cfg_.position_noise_scale;
  }
  T velocity_sigma(const GnssIn<T>& g) const {
    return (g.s_acc_m_s > T(0) ? g.s_acc_m_s : cfg_.default_s_acc_m_s) * cfg_.velocity_noise_scale;
  }
  // Position (and velocity) of the body at the fix, covariance of the fix's accuracy.
  void place_at_fix(const GnssIn<T>& g) {
    StateVec x = filter_.state();
    Cov P = filter_.error_covariance();
    fusion::seg<fusion::State::Position>(x) =
        projection_.to_ned(g.lat_1e7, g.lon_1e7, g.height_m) - filter_.orientation() * cfg_.lever_arm_b;
    diag<fusion::State::Position>(P, position_sigma(g));
    if (std::isfinite(g.v_n.x()) && std::isfinite(g.v_n.y())) {
      Vec3 v = g.v_n;
      if (!std::isfinite(v.z())) v.z() = filter_.velocity().z();
      fusion::seg<fusion::State::Velocity>(x) = v;
      diag<fusion::State::Velocity>(P, Vec3::Constant(velocity_sigma(g)));
      velocity_known_ = true;
    }
    filter_.set_state(x);
    filter_.set_error_covariance(P);
    output_.mark_dirty();
  }

  void on_gnss(const GnssIn<T>& fix) {
    remember_fix(fix);
    const Vec3 z = projection_.to_ned(fix.lat_1e7, fix.lon_1e7, fix.height_m);
    // The fix's velocity as the grid's (local_projection.hpp), which the velocity state is; the
    // shear taken at the filter's position once navigating (a gated fix, an outlier, must not
    // change anything), at the fix before.
    GnssIn<T> g = fix;
    if (std::isfinite(g.v_n.x()) && std::isfinite(g.v_n.y()))
      g.v_n = projection_.grid_velocity(phase_ == Phase::Navigating ? filter_.position() : z, g.v_n);
    last_fix_ = g;
    if (phase_ == Phase::Leveling) {  // the position is placed when leveling ends
      ++counts_.while_leveling;
      return;
    }
    if (phase_ == Phase::Heading && use_gnss_heading_ && feed_alignment(g)) {
      ++counts_.alignment_only;
      return;
    }
    const Vec3 sp = position_sigma(g);
    const Mat3 R = sp.cwiseProduct(sp).asDiagonal();
    const T yaw_before = forward_yaw();
    const auto r = filter_.fuse_gnss_position(z, R, cfg_.lever_arm_b, cfg_.gnss_gate_nis3);
    // Fused before the heading is known, a fix turns the free-yaw frame (the yaw is free, so a
    // fix in motion moves it): the chord's yaws, taken in that frame, turn with it.
    if (phase_ == Phase::Heading) {
      const T d = forward_yaw() - yaw_before;
      const T turn = std::atan2(std::sin(d), std::cos(d));  // in (-pi, pi]
      chord_.turn(turn);
      prev_yaw_free_ += turn;
    }
    count(r, NoteStream::GnssPosition, g.t_us, counts_.gnss_position);
    if (r.accepted()) {
      last_fused_fix_us_ = g.t_us;
      output_.mark_dirty();  // a fix can move the state by metres: the output is re-propagated
    }
    // A gated position leaves the fix's velocity to its own gate (a receiver whose reported
    // accuracy is too small for its positions still holds the heading through the velocity);
    // after a reset the velocity is the fix's already.
    gated_in_row_ = r.status == fusion::UpdateStatus::Gated ? gated_in_row_ + 1 : 0;
    if (cfg_.reset_after_gated > 0 && gated_in_row_ >= cfg_.reset_after_gated) {
      place_at_fix(g);
      ++counts_.position_resets;
      tell(Note<T>{g.t_us, NoteKind::PositionReset, NoteStream::GnssPosition});
      gated_in_row_ = 0;
      return;
    }
    if (!cfg_.use_gnss_velocity || !std::isfinite(g.v_n.x()) || !std::isfinite(g.v_n.y())) return;
    ++counts_.gnss_velocity.received;
    const T s = velocity_sigma(g);
    output_.mark_dirty();
    if (std::isfinite(g.v_n.z())) {
      count(filter_.fuse_gnss_velocity(g.v_n, Mat3::Identity() * (s * s), cfg_.lever_arm_b, cfg_.gnss_gate_nis3),
            NoteStream::GnssVelocity, g.t_us, counts_.gnss_velocity);
    } else {
      count(filter_.fuse_gnss_horizontal_velocity(g.v_n.template head<2>(), Eigen::Matrix<T, 2, 2>::Identity() * (s * s),
                                                  cfg_.lever_arm_b, cfg_.gnss_gate_nis2),
            NoteStream::GnssVelocity, g.t_us, counts_.gnss_velocity);
    }
  }

  void on_mag(const MagItem& m) {
    last_mag_b_ = m.m_b;
    have_mag_ = true;
    if (!cfg_.use_mag) return;
    if (phase_ == Phase::Heading && !use_gnss_heading_) {
      align_with_mag(m.m_b);
      return;
    }
    if (phase_ != Phase::Navigating) return;
    if (!field_known_) {
      init_field(m.m_b);
      return;
    }
    if (!mag_plausible(m)) {
      ++counts_.mag_suspended;
      return;
    }
    const T s2 = cfg_.mag_noise_uT * cfg_.mag_noise_uT;
    count(nudge([&] { return filter_.fuse_mag(m.m_b, Mat3::Identity() * s2, cfg_.mag_gate_nis); }), NoteStream::Mag, m.t_us,
          counts_.mag);
  }

  // The magnetometer judge (mag_judge.hpp): true while the sample may be fused.
  bool mag_plausible(const MagItem& m) {
    const Vec3 m_n = filter_.orientation() * (m.m_b - fusion::seg<fusion::State::MagnetometerBias>(filter_.state()));
    const T bias_sigma = std::sqrt(
        fusion::cov<fusion::State::MagnetometerBias, fusion::State::MagnetometerBias>(filter_.error_covariance())
            .diagonal()
            .maxCoeff());
    return mag_judge_.add(m.t_us, m_n, cfg_.field_n_uT, bias_sigma, cfg_);
  }

  // Per-sample aids at the filter's time.
  void aids(const Sample& s) {
    // The rate without the gyro's zero-rate offset (the bias state, rad/s): a consumer gyro's
    // offset of a few deg/s would otherwise keep the device from ever looking still.
    const Vec3 b_w = fusion::seg<fusion::State::DeltaAngleBias>(filter_.state()) * cfg_.imu_rate_hz;
    const bool anchored = still_.add(s.f_b, s.w_b - b_w, g());
    typename StepDetector<T, kStepCapacity>::Step step;
    if (cfg_.walking && steps_.add(s.t_us, s.f_b.norm(), step) && phase_ == Phase::Navigating) {
      ++counts_.steps;
      // A forward axis within ~17 deg of the vertical has no usable heading.
      const Vec3 c = filter_.orientation() * Vec3::UnitX();
      if (dt_of(s.t_us - last_fused_fix_us_) >= cfg_.walking_gnss_gap_s && c.template head<2>().norm() >= T(0.3)) {
        const Vec3 sd(cfg_.walking_speed_noise_m_s, cfg_.walking_lateral_noise_m_s, cfg_.walking_vertical_noise_m_s);
        const auto st = noted(nudge([&] {
                                return filter_.fuse_pedestrian_velocity(Vec3(step.speed(), T(0), T(0)),
                                                                        Mat3(sd.cwiseProduct(sd).asDiagonal()),
                                                                        cfg_.walking_gate_nis);
                              }),
                              NoteStream::Step, s.t_us);
        if (st == fusion::UpdateStatus::Accepted) ++counts_.steps_fused;
      }
    }
    if (cfg_.zupt && zupt_every_ > 0 && ++since_zupt_ >= zupt_every_) {
      since_zupt_ = 0;
      // The still period's anchor (the mean specific force where it began) where the host's pass
      // checks it: with the vehicle aid, and without a platform aid while GNSS aids; not walking.
      const bool still = checked(s.t_us) ? anchored : still_.quiet();
      const bool rest = still && filter_.velocity().norm() < cfg_.zupt_max_speed_m_s && at_rest(s.t_us);
      if (rest && !was_at_rest_) ++counts_.still_periods;
      was_at_rest_ = rest;
      if (rest) {
        const T n2 = cfg_.zupt_noise_m_s * cfg_.zupt_noise_m_s;
        const T gate = aided(s.t_us) ? cfg_.zupt_aided_gate_nis : cfg_.zupt_gate_nis;
        const auto st = noted(nudge([&] { return filter_.fuse_zero_velocity(Mat3::Identity() * n2, gate); }),
                              NoteStream::Zupt, s.t_us);
        if (st == fusion::UpdateStatus::Accepted) {
          ++counts_.zupt;
          velocity_known_ = true;
        }
        else if (st == fusion::UpdateStatus::Gated) ++counts_.zupt_gated;
        if (st == fusion::UpdateStatus::Accepted && cfg_.zaru) {
          const T fs = cfg_.imu_rate_hz, sr = cfg_.zaru_noise_rad_s / fs;
          if (noted(nudge([&] {
                      return filter_.fuse_zero_angular_rate((still_.mean_rate() + b_w) / fs, Mat3::Identity() * (sr * sr));
                    }),
                    NoteStream::Zaru, s.t_us) == fusion::UpdateStatus::Accepted)
            ++counts_.zaru;
        }
      }
    }
    if (cfg_.vehicle && phase_ == Phase::Navigating && vehicle_every_ > 0 && ++since_vehicle_ >= vehicle_every_) {
      since_vehicle_ = 0;
      if (filter_.velocity().norm() >= cfg_.vehicle_min_speed_m_s) {
        Eigen::Matrix<T, 2, 2> R = Eigen::Matrix<T, 2, 2>::Zero();
        R(0, 0) = cfg_.vehicle_lateral_noise_m_s * cfg_.vehicle_lateral_noise_m_s;
        R(1, 1) = cfg_.vehicle_vertical_noise_m_s * cfg_.vehicle_vertical_noise_m_s;
        if (noted(nudge([&] { return filter_.fuse_nonholonomic(cfg_.C_vb, R, cfg_.vehicle_gate_nis); }),
                  NoteStream::Vehicle, s.t_us) == fusion::UpdateStatus::Accepted)
          ++counts_.vehicle;
      }
    }
  }

  // GNSS aids: a position fused within zupt_aided_window_s (the host's zupt.aided_window_s).
  bool aided(std::int64_t t_us) const {
    return last_fused_fix_us_ != 0 && dt_of(t_us - last_fused_fix_us_) < cfg_.zupt_aided_window_s;
  }
  // Whether a still window gets the host's further checks (the anchor, the rate against the bias).
  bool checked(std::int64_t t_us) const { return cfg_.vehicle || (!cfg_.walking && aided(t_us)); }
  // The host's checks on a still window (still_detector.hpp, as Pass::apply_aids makes them): the
  // specific force is gravity; in vehicle mode while GNSS aids also no ZUPT above the aid's
  // minimum speed (the filter's estimate: in a gap nothing holds it, and a car that stopped there
  // would not be taken for stopped); in vehicle mode, and without the walking aid while GNSS aids, the rate is
  // the gyro bias (a car pulling away smoothly turns a little, a hand-held walker sways).
  bool at_rest(std::int64_t t_us) const {
    if (!force_is_gravity(filter_, still_.mean_force(), cfg_.still.gravity_tol_m_s2)) return false;
    if (!checked(t_us)) return true;
    if (cfg_.vehicle && aided(t_us) && filter_.velocity().norm() > cfg_.vehicle_min_speed_m_s) return false;  // still needs a stop
    // The detector's rate has the bias state taken out already; gated as the ZUPT is (while GNSS
    // aids the stricter gate: the free-inertial one may be none).
    return rate_is_bias(filter_, Vec3(still_.mean_rate() / cfg_.imu_rate_hz), cfg_.zaru_noise_rad_s / cfg_.imu_rate_hz,
                        aided(t_us) ? cfg_.zupt_aided_gate_nis : cfg_.zupt_gate_nis);
  }

  // Every update goes through here: the observer is told, and an accepted update's covariance
  // is checked (repaired when it is not positive: fusion/covariance_repair.hpp).
  template <int M>
  fusion::UpdateStatus noted(const fusion::UpdateResult<T, M>& r, NoteStream stream, std::int64_t t_us) {
    if (observer_) {
      const bool failed = r.status == fusion::UpdateStatus::NumericalFailure;
      tell(Note<T>{t_us, NoteKind::Update, stream, r.status, static_cast<std::uint8_t>(M), r.nis,
                   failed ? std::numeric_limits<T>::quiet_NaN() : T(std::log(r.S.determinant()))});
    }
    if (r.accepted() && fusion::covariance_needs_repair(filter_.error_covariance())) {
      Cov P = filter_.error_covariance();
      if (fusion::repair_covariance(P)) {
        filter_.set_error_covariance(P);
        ++counts_.covariance_repairs;
        tell(Note<T>{t_us, NoteKind::CovarianceRepair, NoteStream::Filter});
      }
    }
    return r.status;
  }
  // The same, counted into a sensor's counts.
  template <int M>
  void count(const fusion::UpdateResult<T, M>& r, NoteStream stream, std::int64_t t_us, SensorCounts& c) {
    switch (noted(r, stream, t_us)) {
      case fusion::UpdateStatus::Accepted: ++c.fused; break;
      case fusion::UpdateStatus::Gated: ++c.gated; break;
      case fusion::UpdateStatus::NumericalFailure: ++c.refused; break;
    }
  }
  void tell(const Note<T>& n) const {
    if (observer_) observer_(observer_context_, n);
  }

  // An update that moves the state a little (magnetometer, ZUPT / ZARU, vehicle, step): its
  // correction is carried to the output as itself instead of a re-propagation over the horizon.
  template <class Update>
  auto nudge(Update&& update) {
    const StateVec x0 = filter_.state();
    const auto r = update();
    if (r.accepted()) output_.add_correction(filter_.state(), x0);
    return r;
  }

  Config<T> cfg_;
  Filter filter_;
  Ring<Sample, kImuCapacity> imu_;
  TimeQueue<MagItem, kMagCapacity> mag_;
  TimeQueue<GnssIn<T>, kGnssCapacity> gnss_;
  StillDetector<T, kStillCapacity> still_;
  StepDetector<T, kStepCapacity> steps_;
  std::int64_t last_fused_fix_us_ = 0;
  LocalProjection<T> projection_;
  Counts counts_;
  std::int64_t horizon_us_ = 0;
  int zupt_every_ = 0, vehicle_every_ = 0;

  Phase phase_ = Phase::Leveling;
  bool started_ = false;
  std::int64_t t_d_ = 0;  // the delayed filter's time
  bool have_newest_ = false;
  std::int64_t newest_t_ = 0;

  LevelingWindow<T> level_;
  bool use_gnss_heading_ = false;
  bool have_mag_ = false, have_fix_ = false, field_known_ = false;
  Vec3 last_mag_b_ = Vec3::Zero();
  MagJudge<T> mag_judge_;
  GnssIn<T> last_fix_, prev_fix_, anchor_;
  MeanYaw<T> chord_;  // the free frame's yaw at the fixes along the chord from anchor_
  T prev_yaw_free_ = T(0);
  bool moved_ = false, have_prev_fix_ = false;
  // The velocity was known once since leveling (a still leveling window, a fused ZUPT, a fix
  // with velocity): the free-yaw system's velocity then beats a chord's mean velocity.
  bool velocity_known_ = false;
  Vec3 prev_v_ins_ = Vec3::Zero();
  YawFromVelocityIncrements<T> aligner_;
  MotionLeveling<T> motion_level_;
  bool level_still_ = false, motion_seen_ = false;
  int gated_in_row_ = 0;
  int since_zupt_ = 0, since_vehicle_ = 0;
  bool was_at_rest_ = false;  // the last ZUPT check found the device at rest

  OutputPredictor<T, Layout> output_;
  Observer<T> observer_ = nullptr;
  void* observer_context_ = nullptr;
};

}  // namespace imunav::online

#include "imunav/online/engine_alignment.hpp"
