#include "initial_alignment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>


#include "imunav/base/error.hpp"
#include "imunav/online/motion_leveling.hpp"
#include "imunav/online/still_detector.hpp"
#include "pass.hpp"
#include "text.hpp"

namespace imunav::engine {

using fusion::cov;
using fusion::seg;
namespace State = fusion::State;

namespace {

StillWindow leveling_window(const std::vector<imunav::ImuSample>& imu, const Eigen::Matrix3d& R_bs, double window_s) {
  StillWindow out;
  std::size_t n = 0;
  while (n < imu.size() && (imu[n].t <= imu[0].t + window_s || n < 2)) ++n;
  online::LevelingWindow<double> lw;
  for (std::size_t i = 0; i < n; ++i) lw.add(R_bs * imu[i].f_s, R_bs * imu[i].w_s);
  out.f_b = lw.mean_f();
  out.w_b = lw.mean_w();
  out.still = lw.still();  // stationary: small scatter, a plausible gravity magnitude
  out.t_end = imu[n - 1].t;
  return out;
}

// Tilt-compensated magnetometer heading from the mean field over the leveling window.
void mag_heading(const imunav::Dataset& data, const imunav::InitConfig& ic, const Setup& su, FuseSummary& sum,
                 InitialHeading& h) {
  const double t0 = data.imu.front().t;
  Eigen::Vector3d m_sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& m : data.mag) {
    if (m.t < t0) continue;
    if (m.t > su.still.t_end && n >= 5) break;
    m_sum += su.R_bs * m.m_s;
    ++n;
  }
  if (n == 0)
    throw InputError(data.dir, 0, "", "no magnetometer sample after the first IMU sample for the initial heading",
                     FieldKind::none);
  const Eigen::Vector3d m_b = m_sum / n;
  const double ratio = m_b.norm() / sum.field_ned_ut.norm();
  if (ratio < 0.75 || ratio > 1.33)
    sum.warnings.push_back("magnetometer magnitude " + number_text(m_b.norm(), 3) + " uT against " +
                           number_text(sum.field_ned_ut.norm(), 3) +
                           " uT of the field model: uncalibrated? (imunav calibrate mag); the initial heading may be wrong");
  const Eigen::Vector3d m_level = fusion::quat_from_euler(su.roll, su.pitch, 0.0) * m_b;
  h.source = "mag";
  h.known = true;
  h.sigma = ic.sigma_yaw_deg * kDeg;
  h.yaw = std::atan2(sum.field_ned_ut.y(), sum.field_ned_ut.x()) - std::atan2(m_level.y(), m_level.x());
}

}  // namespace

Eigen::Matrix3d attitude_covariance(const Eigen::Quaterniond& q_nb, double s_rp, double s_yaw) {
  const Eigen::Matrix3d R = q_nb.toRotationMatrix();
  const Eigen::Vector3d var_n(s_rp * s_rp, s_rp * s_rp, s_yaw * s_yaw);
  return R.transpose() * var_n.asDiagonal() * R;
}

namespace {

// The fixes of the in-motion leveling's window (online/motion_leveling.hpp, motion_leveling::
// kWindow_s after the first IMU sample, and not after the last) that carry a horizontal velocity.
std::vector<const imunav::GnssSample*> leveling_fixes(const imunav::Dataset& data, const imunav::Config& config) {
  const double t0 = data.imu.front().t;
  const double t1 = std::min(t0 + online::motion_leveling::kWindow_s, data.imu.back().t);
  std::vector<const imunav::GnssSample*> fixes;
  for (const auto& g : data.gnss)
    if (g.t >= t0 && g.t <= t1 && gnss_usable(g, config.gnss) && has_horizontal_velocity(g)) fixes.push_back(&g);
  return fixes;
}

// Fixes the host's fit holds at most (20 Hz over the window: 100).
constexpr int kMotionLevelingCapacity = 256;
using HostMotionLeveling = online::MotionLeveling<double, kMotionLevelingCapacity>;

// Leveling in motion, the optimisation-based coarse alignment (Wu and Pan, IEEE TAES 49(4),
// 2013, the velocity integration formula): the fit of online/motion_leveling.hpp, the online
// engine's, over the IMU from its first sample and the window's fixes. Its rotation R_nbL has the
// start's roll and pitch whatever the start's acceleration; the mean specific force is right
// only without acceleration (in a curve at 22 m/s its roll was 14 deg off). False when there are
// not enough fixes or the fit is poor.
bool level_from_velocity(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, double g0,
                         const std::vector<const imunav::GnssSample*>& fixes, HostMotionLeveling::Result& out) {
  const std::vector<imunav::ImuSample>& imu = data.imu;
  const double t0 = imu.front().t;
  const auto us = [&](double t) { return static_cast<std::int64_t>(std::llround((t - t0) * 1e6)); };
  // The rates go in raw. The online engine takes its bias state off them (a still window's mean
  // rate), which on a host is a coin flip: a window that looks still while the fixes move (a
  // smooth curve) holds the turn rate in its mean, and taking it off as a bias made four of ten
  // simulated cuts worse (phone-highway from 150 s forward 4.2 -> 23.4 m) and two better. Online,
  // raw rates were worse: the multicopter cuts, whose hover is still, lost their heading.
  auto ml = std::make_unique<HostMotionLeveling>();
  ml->start(0);
  std::size_t j = 0;
  for (; j < fixes.size() && fixes[j]->t <= t0; ++j) ml->add_fix(us(fixes[j]->t), fixes[j]->v_ned, s_acc_of(*fixes[j], config.gnss));
  for (std::size_t k = 1; k < imu.size() && j < fixes.size(); ++k) {
    ml->add_imu(su.f_b(k), su.w_b(k), us(imu[k].t));
    for (; j < fixes.size() && fixes[j]->t <= imu[k].t; ++j)  // at the IMU epoch at or after it
      ml->add_fix(us(fixes[j]->t), fixes[j]->v_ned, s_acc_of(*fixes[j], config.gnss));
  }
  return ml->solve(g0, config.init.sigma_accel_bias_m_s2, config.init.sigma_gyro_bias_deg_s * kDeg, out);
}

}  // namespace

void level(const imunav::Dataset& data, const imunav::Config& config, Setup& su, FuseSummary& sum) {
  const imunav::InitConfig& ic = config.init;
  su.still = leveling_window(*su.imu, su.R_bs, ic.still_window_s);
  su.roll = std::atan2(-su.still.f_b.y(), -su.still.f_b.z());
  su.pitch = std::atan2(su.still.f_b.x(), std::hypot(su.still.f_b.y(), su.still.f_b.z()));
  Alignment& al = sum.alignment;
  al.leveling = su.still.still ? "still" : "specific_force";
  // A window that looks still may be a car braking or in a curve on a smooth road (no vibration:
  // a simulated car braking at 3.8 m/s^2 looked still, and its pitch came out 21 deg off): the
  // fixes decide when they show motion.
  const std::vector<const imunav::GnssSample*> fixes =
      su.gnss_on ? leveling_fixes(data, config) : std::vector<const imunav::GnssSample*>{};
  const bool fixes_move = std::any_of(fixes.begin(), fixes.end(), [&](const imunav::GnssSample* g) {
    return online::motion_leveling::fix_moves(g->v_ned.head<2>().norm(), s_acc_of(*g, config.gnss),
                                              ic.course_min_speed_m_s);
  });
  if (su.still.still && !fixes_move) return;
  HostMotionLeveling::Result a;
  if (level_from_velocity(data, config, su, sum.gravity_m_s2, fixes, a)) {
    const Eigen::Vector3d rpy = fusion::euler_from_quat<double>(Eigen::Quaterniond(a.R_nbL));
    const double roll = rpy.x(), pitch = rpy.y();
    char line[300];
    std::snprintf(line, sizeof line,
                  "%s: leveled from the GNSS velocities of the first %.0f s against the IMU (roll %.1f, pitch %.1f deg; "
                  "the mean specific force gave %.1f, %.1f deg)",
                  su.still.still ? "a start in motion (the fixes move)"
                                 : ("the first " + number_text(ic.still_window_s) + " s do not look stationary").c_str(),
                  online::motion_leveling::kWindow_s, roll / kDeg, pitch / kDeg, su.roll / kDeg, su.pitch / kDeg);
    sum.warnings.push_back(line);
    su.roll = roll;
    su.pitch = pitch;
    al.leveling = "velocity_increments";
    al.leveling_residual_deg = a.residual_rad / kDeg;
    if (a.excitation >= ic.alignment_min_dv_m_s) {
      su.start_yaw = rpy.z();
      su.start_sigma_yaw = std::max(a.sigma_yaw, 1.0 * kDeg);
    }
    return;
  }
  if (su.still.still) return;  // the fixes move, but too few carry a velocity: the still window stands
  sum.warnings.push_back("the first " + number_text(ic.still_window_s) +
                         " s do not look stationary: leveling from the mean specific force anyway");
}

// A start's motion fit whose yaw sigma is within this is the heading when the in-motion
// alignment never happens (initial_heading).
constexpr double kStartFitFallbackMaxSigma_deg = 10.0;

// auto: GNSS in-motion alignment when there is GNSS (it needs no magnetometer calibration),
// else the magnetometer, else init.heading_deg; a GNSS alignment that never happens falls back
// the same way (align()).
InitialHeading initial_heading(const imunav::Dataset& data, const imunav::Config& config, const Setup& su,
                               FuseSummary& sum) {
  const imunav::InitConfig& ic = config.init;
  InitialHeading heading;
  heading.source = ic.heading_source;
  if (heading.source == "auto") heading.source = su.gnss_on ? "course" : su.mag_on ? "mag" : "fixed";
  if (heading.source == "mag" && !su.mag_on)
    throw InputError(data.dir, 0, "init.heading_source",
                     "init.heading_source is 'mag' but there is no magnetometer data (or mag.enabled is false)",
                     FieldKind::none);
  if (heading.source == "course" && !su.gnss_on)
    throw InputError(data.dir, 0, "init.heading_source", "init.heading_source is 'course' but there is no usable GNSS data",
                     FieldKind::none);
  if (ic.heading_source == "auto" && heading.source == "fixed")
    sum.warnings.push_back("no magnetometer and no GNSS: the initial heading is init.heading_deg and cannot be corrected");
  heading.known = heading.source != "course";
  heading.yaw = heading.source == "fixed" ? ic.heading_deg * kDeg : 0.0;
  heading.sigma = heading.known ? ic.sigma_yaw_deg * kDeg : M_PI;
  if (heading.source == "mag") mag_heading(data, ic, su, sum, heading);
  return heading;
}

namespace {

// Unmodelled acceleration of a moving start (a car pulling away or braking), m/s^2: what a
// straight-line fit of the first fixes misses at the first IMU sample.
constexpr double kStartAccel_m_s2 = 1.0;
// The first fixes of a moving start that the velocity fit takes, s after the first IMU sample.
constexpr double kStartFitWindow_s = 3.5;

// Velocity at t0 of a start in motion, from the first fixes. A fix with its own velocity gives
// it; else a straight line p_i = p_a + v (t_i - t0) fitted to the fixes in the first seconds
// (weighted by their accuracies). Its 1-sigma adds the unmodelled acceleration over the time
// from t0 to where the fixes are. False when there is nothing to fit (fewer than two fixes,
// less than 0.5 s apart).
struct StartVelocity {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_noise = Eigen::Vector3d::Zero();  // from the fixes' noise alone
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();        // with the unmodelled acceleration
};
bool moving_start_velocity(const std::vector<const imunav::GnssSample*>& fixes, double t0, const imunav::GnssConfig& gc,
                           const earth::LocalFrame& frame, StartVelocity& out) {
  if (fixes.empty()) return false;
  const imunav::GnssSample& first = *fixes.front();
  if (has_horizontal_velocity(first)) {
    const double s = s_acc_of(first, gc);
    const bool vd_known = std::isfinite(first.v_ned.z());
    out.v = Eigen::Vector3d(first.v_ned.x(), first.v_ned.y(), vd_known ? first.v_ned.z() : 0.0);
    out.sigma_noise = Eigen::Vector3d(s, s, vd_known ? s : 1.0);
    out.sigma = out.sigma_noise + Eigen::Vector3d::Constant(kStartAccel_m_s2 * std::abs(first.t - t0));
    return true;
  }
  if (fixes.size() < 2 || fixes.back()->t - first.t < 0.5) return false;
  // Weighted least squares per axis: p = a + v tau, tau = t - t0, weights 1 / acc^2.
  Eigen::Vector3d sw = Eigen::Vector3d::Zero(), swt = sw, swtt = sw, swp = sw, swtp = sw;
  for (const imunav::GnssSample* g : fixes) {
    const double tau = g->t - t0;
    const double h = h_acc_of(*g, gc), vv = v_acc_of(*g, gc);
    const Eigen::Vector3d w(1.0 / (h * h), 1.0 / (h * h), 1.0 / (vv * vv));
    const Eigen::Vector3d p = frame.to_ned({g->lat_deg, g->lon_deg, g->alt_m});
    sw += w;
    swt += w * tau;
    swtt += w * tau * tau;
    swp += w.cwiseProduct(p);
    swtp += (w * tau).cwiseProduct(p);
  }
  for (int i = 0; i < 3; ++i) {
    const double det = sw[i] * swtt[i] - swt[i] * swt[i];
    out.v[i] = (sw[i] * swtp[i] - swt[i] * swp[i]) / det;
    out.sigma_noise[i] = std::sqrt(sw[i] / det);  // var(v) = sum w / det
    out.sigma[i] = out.sigma_noise[i] + kStartAccel_m_s2 * swt[i] / sw[i];
  }
  return true;
}

}  // namespace

void initial_position(const imunav::Dataset& data, const imunav::Config& config, Setup& su, FuseSummary& sum) {
  if (!su.gnss_on) return;
  const double t0 = data.imu.front().t;
  const imunav::GnssSample* best = nullptr;
  std::vector<const imunav::GnssSample*> first_fixes;
  for (const auto& g : data.gnss) {
    if (!gnss_usable(g, config.gnss)) continue;
    if (!best || std::abs(g.t - t0) < std::abs(best->t - t0)) best = &g;
    if (g.t >= t0 - 0.5 && g.t <= t0 + kStartFitWindow_s) first_fixes.push_back(&g);
  }
  // A start in motion. The fixes decide when they clearly move (3 sigma of their noise): the IMU
  // cannot tell, driving straight at a constant speed looks as still to it as standing. When
  // they cannot tell, the start is at rest; after a leveling window that was not still, with a
  // sigma that covers the speed they show (taking that speed itself made a car that pulls away
  // from a stop start at 2.4 m/s instead of 0.3 m/s).
  su.v0.setZero();
  su.sigma_v0 = Eigen::Vector3d::Constant(config.init.sigma_velocity_m_s);
  StartVelocity sv;
  bool moving = false;
  if (moving_start_velocity(first_fixes, t0, config.gnss, su.frame, sv)) {
    const double speed = std::hypot(sv.v.x(), sv.v.y());
    const double noise = std::hypot(sv.sigma_noise.x(), sv.sigma_noise.y());
    moving = speed > std::max(3.0 * noise, config.init.course_min_speed_m_s);
    if (moving) {
      su.v0 = sv.v;
      su.sigma_v0 = sv.sigma.cwiseMax(config.init.sigma_velocity_m_s);
      sum.alignment.velocity_source = "gnss";
    } else if (!su.still.still) {
      su.sigma_v0.head<2>().setConstant(std::max(config.init.sigma_velocity_m_s, speed + noise));
    }
  }
  su.start_at_rest = !moving;
  sum.alignment.speed_m_s = std::hypot(su.v0.x(), su.v0.y());
  // The fix carried back to t0 with that velocity; its uncertainty grown by the velocity's over
  // the time between them, and by 2 m/s of unknown motion at a start taken as still.
  const double dt = best->t - t0;
  su.p0 = su.frame.to_ned({best->lat_deg, best->lon_deg, best->alt_m}) - su.v0 * dt;
  const Eigen::Vector3d grow = moving ? Eigen::Vector3d(su.sigma_v0 * std::abs(dt) +
                                                     Eigen::Vector3d::Constant(0.5 * kStartAccel_m_s2 * dt * dt))
                                   : Eigen::Vector3d::Constant(2.0 * std::abs(dt));
  const double h = h_acc_of(*best, config.gnss);
  su.sigma_p0 = Eigen::Vector3d(h, h, v_acc_of(*best, config.gnss)) + grow;
}

void align(const imunav::Dataset& data, const imunav::Config& config, const Setup& su, FuseSummary& sum,
           InitialHeading& heading) {
  const double t0 = data.imu.front().t;
  Alignment& al = sum.alignment;
  al.t = t0;
  al.still = su.still.still;
  al.roll_deg = su.roll / kDeg;
  al.pitch_deg = su.pitch / kDeg;
  al.heading_source = heading.source;

  // GNSS in-motion alignment, post-processed: a first pass runs to the alignment, the heading
  // it finds is carried back to t0 (the free-yaw frame does not change while moving before
  // the alignment), and the trajectory comes from a second pass that knows it from the start.
  // A start in motion whose first fixes turned or changed speed enough: the leveling's fit gave
  // the yaw too (level_from_velocity), and the heading is known from the first sample.
  if (!heading.known && su.start_sigma_yaw <= config.init.alignment_max_sigma_yaw_deg * kDeg) {
    heading.yaw = su.start_yaw;
    heading.sigma = su.start_sigma_yaw;
    heading.known = true;
    al.heading_t = t0;
    al.course_method = "start_fit";
  }
  if (!heading.known) {
    FuseSummary scratch = sum;
    const AlignmentResult a = Pass(data, config, su, scratch).run(heading, nullptr, nullptr, true);
    if (a.aligned) {
      heading.yaw = a.yaw0;
      heading.sigma = a.sigma_yaw0;
      heading.known = true;
      al.heading_t = a.t;
      al.course_method = scratch.alignment.course_method;
    } else if (su.start_sigma_yaw <= kStartFitFallbackMaxSigma_deg * kDeg) {
      // The start's fit, poorer than the alignment waits for but far better than the
      // magnetometer's 30 deg, rather than no heading: a consumer gyro's free-yaw frame, tilted
      // by its unknown offset, may never fit one yaw (a simulated MPU-6050 cut at 150 s: the fit
      // 9.9 deg off at a sigma of 7.3 deg; without it no fix was fused, 47 km).
      char line[200];
      std::snprintf(line, sizeof line,
                    "not enough motion for the GNSS heading alignment: heading from the start's motion fit "
                    "(sigma %.1f deg, where the alignment waits for %.1f)",
                    su.start_sigma_yaw / kDeg, config.init.alignment_max_sigma_yaw_deg);
      sum.warnings.push_back(line);
      heading.yaw = su.start_yaw;
      heading.sigma = su.start_sigma_yaw;
      heading.known = true;
      al.heading_t = t0;
      al.course_method = "start_fit";
    } else if (config.init.heading_source == "auto" && su.mag_on) {
      sum.warnings.push_back("not enough motion for the GNSS heading alignment: heading from the magnetometer");
      mag_heading(data, config.init, su, sum, heading);
    }
  }
  al.heading_source = heading.source;
  al.yaw_deg = heading.yaw / kDeg;
  al.heading_known = heading.known;
  if (heading.known && heading.source != "course") al.heading_t = t0;
  al.heading_sigma_deg = heading.sigma / kDeg;
}

// Heading alignment: rotate the free-yaw attitude by yaw_n about the navigation z axis and
// restart the states that were integrated in the wrong frame (velocity, position, accel bias).
template <class L>
void PassOf<L>::align_heading(double yaw_n, double sigma_yaw, const imunav::GnssSample& g, bool rotate_velocity) {
  const Eigen::AngleAxisd Rz(yaw_n, Eigen::Vector3d::UnitZ());
  const Eigen::Quaterniond q = (Eigen::Quaterniond(Rz) * q_nb_ned()).normalized();
  StateVec x = filter_.state();
  seg<State::Orientation>(x) = fusion::vec_from_quat<double>(su_.nav.in(q));
  if (rotate_velocity) seg<State::Velocity>(x) = su_.nav.in(Eigen::Vector3d(Rz * v_ned()));
  seg<State::DeltaVelocityBias>(x).setZero();
  filter_.set_state(x);
  Cov P = filter_.error_covariance();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::Matrix3d P_th_n = R * cov<State::Orientation, State::Orientation>(P) * R.transpose();
  const double s_rp = std::sqrt(0.5 * (P_th_n(0, 0) + P_th_n(1, 1)));
  for (int idx : {State::Orientation::err_idx, State::DeltaVelocityBias::err_idx}) {
    P.template middleRows<3>(idx).setZero();
    P.template middleCols<3>(idx).setZero();
  }
  cov<State::Orientation, State::Orientation>(P) = attitude_covariance(q, s_rp, sigma_yaw);
  cov<State::DeltaVelocityBias, State::DeltaVelocityBias>(P) =
      Eigen::Matrix3d::Identity() * std::pow(ic_.sigma_accel_bias_m_s2 / su_.fs, 2);
  filter_.set_error_covariance(P);
  reset_to_fix(g);
  heading_known_ = true;
  aligned_now_ = true;
  align_rotation_ = yaw_n;
  Alignment& al = sum_->alignment;
  al.heading_known = true;
  al.heading_t = g.t;
  al.yaw_deg = fusion::euler_from_quat<double>(q).z() / kDeg;
  al.heading_sigma_deg = sigma_yaw / kDeg;
}

// In-motion alignment (alignment.hpp). While still, fixes are fused (yaw does not matter at
// rest); once moving they only feed the yaw fit until it is good enough.
template <class L>
bool PassOf<L>::try_align(const imunav::GnssSample& g) {
  const bool vel = has_horizontal_velocity(g);
  double yaw_fix = NAN, sigma_fix = NAN;
  bool displacement = false;  // the displacement alignment below fed on this fix
  // The chord from course_anchor_ to g: its horizontal NED vector, its time, and its 1-sigma
  // noise (the two fixes' horizontal noises).
  struct Chord {
    Eigen::Vector2d d;
    double dt, noise;
  };
  const auto chord_to = [&](const imunav::GnssSample& f) {
    const Eigen::Vector3d d = su_.frame.to_ned({f.lat_deg, f.lon_deg, f.alt_m}) -
                              su_.frame.to_ned({course_anchor_.lat_deg, course_anchor_.lon_deg, course_anchor_.alt_m});
    return Chord{d.head<2>(), f.t - course_anchor_.t,
                 std::sqrt(gnss_position_noise(f)(0, 0) + gnss_position_noise(course_anchor_)(0, 0))};
  };
  if (vel) {
    const double speed = std::hypot(g.v_ned.x(), g.v_ned.y());
    // Pairs only between fixes that both fed the alignment. While still the fixes are fused, and
    // the inertial increments after an update carry its tilt and bias corrections, which answer
    // the receiver's velocity jitter: a hovering drone's pairs fitted a random yaw with a small
    // sigma (tests/system/multicopter.cpp).
    const bool was_moving = moved_;
    if (speed >= ic_.course_min_speed_m_s) moved_ = true;
    if (have_prev_fix_ && moved_ && g.t - prev_fix_.t < online::kMinPairSpacing_s) return true;
    if (have_prev_fix_ && was_moving) aligner_.add((v_ned() - prev_v_ins_).template head<2>(), (g.v_ned - prev_fix_.v_ned).head<2>());
    if (aligner_.pairs() >= 5 && aligner_.excitation() >= ic_.alignment_min_dv_m_s &&
        aligner_.sigma_yaw() <= ic_.alignment_max_sigma_yaw_deg * kDeg) {
      yaw_fix = aligner_.yaw();
      sigma_fix = std::max(aligner_.sigma_yaw(), 1.0 * kDeg);
      sum_->alignment.course_method = "velocity_increments";
    }
  } else if (have_prev_fix_ && su_.start_at_rest && !ins_chord_failed_) {
    // No velocity in the file, a start at rest (the first fixes show no motion, initial_position):
    // the fixes' displacement from the last fix at rest against the free-yaw frame's own over the
    // same time. The frame's velocity started known (zero), so its displacement is the path in
    // that frame, whatever way the device is mounted: yaw = course(fixes) - course(inertial).
    // Once the inertial speed shows motion the fixes only feed this (an update with an unknown
    // heading would pull the frame's velocity towards them); sigma: the chord's noise angle, the
    // inertial displacement's error from 0.1 m/s^2 of tilt and bias over the chord's time, and 2 deg.
    displacement = true;
    const Eigen::Vector3d p_free = su_.nav.out(filter_.position());
    const Chord c = chord_to(g);
    const Eigen::Vector2d d_ins = (p_free - ins_anchor_ned_).head<2>();
    // Moving: an inertial speed above 3 sigma of the filter's (and course_min_speed_m_s), or a
    // gain of 0.5 m/s since the previous fix (a car pulling away gains 1-2 m/s a second, while at
    // rest the fixes' corrections move it by tenths).
    const Eigen::Matrix3d P_v = P_vv_ned();
    const double s_v = std::sqrt(0.5 * (P_v(0, 0) + P_v(1, 1)));
    const bool gained = (v_ned() - prev_v_ins_).template head<2>().norm() > 0.5;
    if (!moved_ && (gained || v_ned().template head<2>().norm() >= std::max(ic_.course_min_speed_m_s, 3.0 * s_v))) moved_ = true;
    if (!moved_) {
      course_anchor_ = g;  // still at rest: fused, and the anchor follows
      ins_anchor_ned_ = p_free;
    } else if (c.d.norm() > 5.0 * c.noise && d_ins.norm() > 5.0 * c.noise) {
      // The two displacements must agree in length (to a third), or the inertial one is not the
      // path (a drift, a tilt from leveling in motion, a walker's sway taken for a start).
      const double ratio = d_ins.norm() / c.d.norm();
      if (ratio > 0.75 && ratio < 1.0 / 0.75) {
        yaw_fix = std::atan2(c.d.y(), c.d.x()) - std::atan2(d_ins.y(), d_ins.x());
        sigma_fix = std::sqrt(std::pow(c.noise / c.d.norm(), 2) + std::pow(0.05 * c.dt * c.dt / d_ins.norm(), 2) +
                              std::pow(2.0 * kDeg, 2));
        sum_->alignment.course_method = "displacement";
      } else {
        ins_chord_failed_ = true;
      }
    } else if (c.dt > 10.0) {
      ins_chord_failed_ = true;  // no chord in 10 s of motion: the inertial displacement drifts
    }
    if (ins_chord_failed_) {  // the body-x course below, from this fix on, fused again
      moved_ = false;
      course_anchor_ = g;
    }
  } else if (have_prev_fix_) {
    // No velocity in the file, a start in motion: course over ground along the chord from an
    // anchor fix (body x forward, straight travel), once the chord stands well above the noise of
    // its two fixes.
    if (g.t - course_anchor_.t > 30.0) course_anchor_ = prev_fix_;
    const Chord c = chord_to(g);
    if (c.dt > 0 && c.d.norm() / c.dt >= ic_.course_min_speed_m_s && c.d.norm() > 5.0 * c.noise) {
      yaw_fix = std::atan2(c.d.y(), c.d.x()) - fusion::euler_from_quat<double>(q_nb_ned()).z();
      sigma_fix = ic_.sigma_yaw_deg * kDeg;
      sum_->alignment.course_method = "body_x";
    }
  } else {
    course_anchor_ = g;
    ins_anchor_ned_ = su_.nav.out(filter_.position());
  }
  prev_fix_ = g;
  have_prev_fix_ = true;
  if (std::isfinite(yaw_fix)) {
    align_heading(yaw_fix, sigma_fix, g, displacement);  // that velocity is the free frame's own
    return false;  // fuse this fix normally
  }
  // Once moving, an update with an unknown heading would corrupt the biases and rotate the
  // free-yaw frame under the collected increments: the fix only feeds the alignment.
  prev_v_ins_ = v_ned();
  return (vel || displacement) && moved_;
}

// Heading at t0 = the free-yaw start heading rotated like the free frame; its uncertainty
// grows with the z gyro bias uncertainty over the time to the alignment.
template <class L>
AlignmentResult PassOf<L>::alignment_result() const {
  AlignmentResult r;
  r.aligned = true;
  r.t = t_cur_;
  r.yaw0 = start_heading_.yaw + align_rotation_;  // Rz(psi) Rz(yaw) Ry Rx = Rz(yaw + psi) Ry Rx
  const double s_bg =
      std::sqrt(filter_.error_covariance()(State::DeltaAngleBias::err_idx + 2, State::DeltaAngleBias::err_idx + 2)) * su_.fs;
  r.sigma_yaw0 = std::hypot(sum_->alignment.heading_sigma_deg * kDeg, s_bg * (t_cur_ - t0_));
  return r;
}

// The members defined here, for both layouts (the class itself: pass.cpp).
#define IMUNAV_PASS_ALIGNMENT(L)                                                           \
  template void PassOf<L>::align_heading(double, double, const imunav::GnssSample&, bool); \
  template bool PassOf<L>::try_align(const imunav::GnssSample&);                           \
  template AlignmentResult PassOf<L>::alignment_result() const;
IMUNAV_PASS_ALIGNMENT(fusion::Marg22)
IMUNAV_PASS_ALIGNMENT(fusion::ScaleFactors)
#undef IMUNAV_PASS_ALIGNMENT

}  // namespace imunav::engine
