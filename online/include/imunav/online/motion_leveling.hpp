// Leveling a start in motion from GNSS velocity, sample by sample (the host's
// engine/src/initial_alignment.cpp, level_from_velocity): the optimisation-based coarse alignment
// (Wu and Pan, IEEE TAES 49(4), 2013, the velocity integration formula). With bL the body frame
// when it starts and R_bLb(t) integrated from the gyro, for any two fix times t_a < t (earth
// rate neglected over seconds):
//   beta = v_n(t) - v_n(t_a) - g_n (t - t_a) = R_nbL alpha,  alpha = int_ta^t R_bLb f_b dtau.
// The R_nbL that fits every fix against the first best (Wahba's problem, by SVD) has the roll and
// pitch of the body at the start whatever it accelerated (a car in a curve, braking), where the
// mean specific force takes the acceleration for gravity. Fixed capacity, no heap.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace imunav::online {

// The rules both engines apply around the fit (the host's engine/src/initial_alignment.cpp and
// the online engine's level_in_motion), in one place.
namespace motion_leveling {
// The fixes taken: those with a horizontal velocity up to this long after the leveling. Long
// enough that g * T dwarfs the velocities' noise (5 s: 49 m/s against 0.1-0.5 m/s, some 0.3 deg),
// short enough that a consumer gyro's unknown bias (0.5 deg/s) turns the integrated frame by
// little (about 1 deg at the middle of the window).
constexpr double kWindow_s = 5.0;
// At least this many fixes over at least this span, or the fit is not tried.
constexpr int kMinFixes = 3;
constexpr double kMinSpan_s = 2.0;
// A fit whose RMS residual, as an angle, is larger does not describe the start (a gyro far off,
// fixes that jump): the mean specific force stands then.
constexpr double kMaxResidual_rad = 5.0 * 0.0174532925199432958;

// Whether a fix shows the start moving: a horizontal speed above 3 sigma of its speed accuracy
// and above the alignment's minimum course speed. A car that pulls away a few seconds after a
// still second counts: the fit models its acceleration, where the still window's mean specific
// force only holds while it stands (a simulated drive cut before a pull-away: forward 4.80 m
// from the still window, 1.31 m from the fit).
template <typename T>
bool fix_moves(T horizontal_speed, T speed_sigma, T min_course_speed) {
  return horizontal_speed > std::max(T(3) * speed_sigma, min_course_speed);
}
}  // namespace motion_leveling

template <typename T, int kMaxFixes = 64>
class MotionLeveling {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Quat = Eigen::Quaternion<T>;

  struct Result {
    Quat q_nb_now = Quat::Identity();  // the attitude the fit gives the body at the last IMU sample
    Mat3 R_nbL = Mat3::Identity();     // and the body when start() was called
    T sigma_yaw = T(3.14159265358979323846);  // rad, of that attitude's yaw
    T residual_rad = T(0);  // the fit's RMS residual over |beta|, as an angle
    T excitation = T(0);    // m/s, root sum square of the fixes' horizontal velocity changes
  };

  // Field by field, not from a temporary: the object is ~1.8 kB (float), a firmware's stack.
  void start(std::int64_t t_us) {
    active_ = true;
    t_start_us_ = t_prev_us_ = t_first_us_ = t_last_us_ = t_us;
    q_bLb_ = Quat::Identity();
    alpha_.setZero();
    alpha_a_.setZero();
    v_a_.setZero();
    s_acc_ = T(0);
    n_ = 0;
  }
  void stop() { active_ = false; }
  bool active() const { return active_; }
  int fixes() const { return n_; }
  bool full() const { return n_ >= kMaxFixes; }
  // Fix i (0 .. fixes() - 1) against the first: its time after it (s), the specific force
  // integrated since in the start's body frame, and its velocity's change (vd NaN: 0).
  T tau(int i) const { return i > 0 ? tau_[i] : T(0); }
  Vec3 alpha(int i) const { return i > 0 ? alpha_i_[i] : Vec3::Zero(); }
  Vec3 dv(int i) const { return i > 0 ? v_i_[i] : Vec3::Zero(); }
  // Seconds from the first fix to the last.
  T span_s() const { return n_ > 0 ? T(1e-6) * static_cast<T>(t_last_us_ - t_first_us_) : T(0); }

  // The IMU sample at t_us (body frame), over the interval since the previous one.
  void add_imu(const Vec3& f_b, const Vec3& w_b, std::int64_t t_us) {
    if (!active_) return;
    const T dt = T(1e-6) * static_cast<T>(t_us - t_prev_us_);
    t_prev_us_ = t_us;
    if (!(dt > T(0))) return;
    alpha_ += q_bLb_ * (f_b * dt);
    const Vec3 dth = w_b * dt;
    const T a = dth.norm();
    if (a > T(0)) q_bLb_ = (q_bLb_ * Quat(Eigen::AngleAxis<T>(a, dth / a))).normalized();
  }

  // A fix's velocity (NED; vd NaN: taken as 0) at t_us, about the last IMU sample's time; its
  // speed accuracy s_acc.
  void add_fix(std::int64_t t_us, const Vec3& v_n, T s_acc) {
    if (!active_ || n_ >= kMaxFixes) return;
    const Vec3 v(v_n.x(), v_n.y(), std::isfinite(v_n.z()) ? v_n.z() : T(0));
    if (n_ == 0) {
      t_first_us_ = t_us;
      v_a_ = v;
      alpha_a_ = alpha_;
    } else {
      const T tau = T(1e-6) * static_cast<T>(t_us - t_first_us_);
      tau_[n_] = tau;
      alpha_i_[n_] = alpha_ - alpha_a_;
      v_i_[n_] = v - v_a_;  // beta without gravity: g is added in solve()
    }
    s_acc_ = std::max(s_acc_, s_acc);
    t_last_us_ = t_us;
    ++n_;
  }

  // The fit (at least motion_leveling::kMinFixes fixes over kMinSpan_s): false when there are
  // fewer or its residual exceeds max_residual_rad. sigma_yaw: the residual's noise, the first
  // fix's speed accuracy, an accelerometer bias of sigma_ba and a gyro bias of sigma_bg carried
  // through the fit (below).
  bool solve(T g0, T sigma_ba, T sigma_bg, Result& out, T max_residual_rad = T(motion_leveling::kMaxResidual_rad)) const {
    if (n_ < motion_leveling::kMinFixes || span_s() < T(motion_leveling::kMinSpan_s)) return false;
    Mat3 B = Mat3::Zero();
    for (int i = 1; i < n_; ++i) B += beta(i, g0) * alpha_i_[i].transpose();
    const Eigen::JacobiSVD<Mat3> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 U = svd.matrixU(), V = svd.matrixV();
    const T d = (U * V.transpose()).determinant() < T(0) ? T(-1) : T(1);
    const Mat3 R_nbL = U * Vec3(T(1), T(1), d).asDiagonal() * V.transpose();
    T sq = 0, sq_scale = 0, sq_h = 0;
    Mat3 F = Mat3::Zero();  // the rotation's information per unit noise variance, sum |b|^2 I - b b^T
    Vec3 S_b = Vec3::Zero(), S_tb = Vec3::Zero();  // sum b_i, sum tau_i b_i
    for (int i = 1; i < n_; ++i) {
      const Vec3 b = beta(i, g0);
      sq += (b - R_nbL * alpha_i_[i]).squaredNorm();
      sq_scale += b.squaredNorm();
      sq_h += b.template head<2>().squaredNorm();
      F += b.squaredNorm() * Mat3::Identity() - b * b.transpose();
      S_b += b;
      S_tb += tau_[i] * b;
    }
    const T pairs = static_cast<T>(n_ - 1);
    out.residual_rad = std::asin(std::min(T(1), std::sqrt(sq / std::max(sq_scale, T(1e-12)))));
    if (!(out.residual_rad <= max_residual_rad)) return false;
    // First-order errors of the fit (Wahba's problem linearised at R_nbL): errors db_i of beta_i
    // and da_i of alpha_i turn the solution by dtheta = F^-1 sum_i b_i x (db_i - R_nbL da_i), a
    // rotation in the navigation frame whose z is the yaw; u = (F^-1)_z, the yaw's row. Then
    // - white noise of variance w2 per component and pair: w2 u F u^T = w2 (F^-1)_zz;
    // - the first fix's velocity error dv_0 (every db_i = -dv_0): u . (S_b x dv_0), variance
    //   s_acc^2 |u x S_b|^2;
    // - an accelerometer bias e (da_i = tau_i R^T e while the body turns little):
    //   sigma_ba^2 |u x S_tb|^2: mostly a tilt, it turns the yaw only where the betas' lengths
    //   and directions differ;
    // - a gyro bias of sigma_bg over half the time since start() (the integrated frame turns).
    //   Its horizontal part tilts the frame by sigma_bg tau, an error the fit does not carry: with
    //   the default 0.5 deg/s it made the sigmas of a tactical IMU's fits 5-50 times their errors
    //   and those of a consumer gyro (whose offset is larger) still a third of theirs; the fit's
    //   residual (1-2 deg against 0.2-0.4) tells the two apart.
    // (F^-1)_zz grows without bound when the betas lie along one line (a straight pull-away at
    // a constant acceleration: every beta along (a, 0, -g), and a turn about it is mostly yaw).
    // Near that line the fixes' noise spreads the betas and the sigma is too small (errors 1.3-8
    // times it in simulated pull-aways turning at 0.03 rad/s or less, where it stays above 10 deg
    // mostly); from a turn
    // rate of 0.05 rad/s on, RMS error / RMS sigma was 0.7-1.5 (tests/online/motion_leveling.cpp).
    const T white2 = sq / std::max(T(1), T(3) * pairs - T(3));
    const T tr = F.trace();
    const T pi = T(3.14159265358979323846);
    const T s_bg = sigma_bg * T(0.5) * T(1e-6) * static_cast<T>(t_last_us_ - t_start_us_);
    if (!(F.determinant() > T(1e-9) * tr * tr * tr)) {
      out.sigma_yaw = pi;
    } else {
      const Mat3 F_inv = F.inverse();
      const Vec3 u = F_inv.row(2).transpose();
      const T var = white2 * F_inv(2, 2) + s_acc_ * s_acc_ * u.cross(S_b).squaredNorm() +
                    sigma_ba * sigma_ba * u.cross(S_tb).squaredNorm() + s_bg * s_bg;
      out.sigma_yaw = std::min(std::sqrt(var), pi);
    }
    out.excitation = std::sqrt(sq_h);
    out.R_nbL = R_nbL;
    out.q_nb_now = (Quat(R_nbL) * q_bLb_).normalized();
    return true;
  }

 private:
  Vec3 beta(int i, T g0) const { return v_i_[i] - Vec3(T(0), T(0), g0 * tau_[i]); }

  bool active_ = false;
  std::int64_t t_start_us_ = 0, t_prev_us_ = 0, t_first_us_ = 0, t_last_us_ = 0;
  Quat q_bLb_ = Quat::Identity();
  Vec3 alpha_ = Vec3::Zero(), alpha_a_ = Vec3::Zero(), v_a_ = Vec3::Zero();
  T s_acc_ = T(0);
  int n_ = 0;
  T tau_[kMaxFixes] = {};
  Vec3 alpha_i_[kMaxFixes];
  Vec3 v_i_[kMaxFixes];
};

}  // namespace imunav::online
