// Still detection over a trailing window of IMU samples (the host's detector,
// engine/src/motion_aids.cpp, sample by sample): still when over the last `window` samples
//   std(|f_b|) < accel_std,   |mean |f_b| - g| < gravity_tol,   mean |w_b| < gyro_rate,
// with w_b the rate after the gyro's zero-rate offset (the filter's bias estimate) is taken out,
// and, over a still period, the window's mean f_b within accel_change of its value when the
// period began (the host's vehicle.still_accel_change_m_s2): a car pulling away smoothly keeps
// |f| near g and no vibration, but its specific force turns towards the acceleration. For the
// first window of the period that anchor follows the force (as the host's pass: a device
// settling into rest).
// Running sums, recomputed from the window once per wrap so that float rounding cannot build up.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "imunav/fusion/state.hpp"

namespace imunav::online {

// Two checks on a window the detector calls still, which its norms cannot make; the host's pass
// (engine/src/updates.cpp) and the online engine make them with these.
// The window-mean specific force (bias-corrected) is the gravity the attitude predicts,
// f_b = -R_nb^T g_n, within tol: a smooth acceleration passes the detector but tilts f.
template <class Filter, class Vec3, typename T>
bool force_is_gravity(const Filter& f, const Vec3& mean_f_b, T tol) {
  const Vec3 f_pred = -(f.orientation().conjugate() * f.params().gravity.at(f.position()));
  return (mean_f_b - f.accel_bias() - f_pred).norm() < tol;
}
// The window-mean rate against the gyro-bias state: r = z - b_dtheta (delta angle per sample),
// with S = P_bb + R the zero-angular-rate update's innovation covariance, within `gate` (NIS): a
// rolling car's rate is not its gyro bias. sr: the ZARU's noise (rad per sample).
template <class Filter, class Vec3, typename T>
bool rate_is_bias(const Filter& f, const Vec3& r_dtheta, T sr, T gate) {
  using B = fusion::State::DeltaAngleBias;
  const auto S = (fusion::cov<B, B>(f.error_covariance()) + Eigen::Matrix<T, 3, 3>::Identity() * (sr * sr)).eval();
  return r_dtheta.dot(S.ldlt().solve(r_dtheta)) <= gate;
}

// The leveling window (the host's initial_alignment.cpp and the online engine): the sums of the
// specific force and the rate over the first samples, and whether the device was still there:
// the per-axis scatter of both small, |mean f| near gravity and the mean rate below what a
// consumer gyro's zero-rate offset reaches (0.1 rad/s, 5.7 deg/s: the offset itself is what the
// window measures as the initial gyro bias). The scatter, not the mean rate, tells rest from
// motion there; the detector below tests the mean rate once that offset is known and taken out.
template <typename T>
class LevelingWindow {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  void clear() { *this = LevelingWindow(); }
  void add(const Vec3& f_b, const Vec3& w_b) {
    sf_ += f_b;
    sw_ += w_b;
    qf_ += f_b.cwiseAbs2();
    qw_ += w_b.cwiseAbs2();
    ++n_;
  }
  int size() const { return n_; }
  Vec3 mean_f() const { return sf_ / T(n_); }
  Vec3 mean_w() const { return sw_ / T(n_); }
  bool still() const {
    const Vec3 f = mean_f(), w = mean_w();
    const Vec3 sd_f = (qf_ / T(n_) - f.cwiseAbs2()).cwiseMax(T(0)).cwiseSqrt();
    const Vec3 sd_w = (qw_ / T(n_) - w.cwiseAbs2()).cwiseMax(T(0)).cwiseSqrt();
    return sd_f.maxCoeff() < T(0.3) && sd_w.maxCoeff() < T(0.03) && w.norm() < T(0.1) &&
           std::abs(f.norm() - T(9.8)) < T(1.0);
  }

 private:
  Vec3 sf_ = Vec3::Zero(), sw_ = Vec3::Zero(), qf_ = Vec3::Zero(), qw_ = Vec3::Zero();
  int n_ = 0;
};

template <typename T>
struct StillThresholds {
  T accel_std_m_s2 = T(0.15);
  T gravity_tol_m_s2 = T(0.5);
  T gyro_rad_s = T(0.05);
  T accel_change_m_s2 = T(0.2);
};

template <typename T, int N>
class StillDetector {
  static_assert(N >= 2, "window capacity");

 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  // window: samples in the window (clamped to 2..N).
  void configure(int window, const StillThresholds<T>& th) {
    window_ = std::max(2, std::min(N, window));
    th_ = th;
    clear();
  }
  void clear() {
    n_ = pos_ = 0;
    sa_ = sa2_ = sg_ = T(0);
    sf_.setZero();
    sw_.setZero();
    quiet_ = false;
  }
  int window() const { return window_; }
  // The mean rate over the window (the zero-angular-rate update's measurement).
  Vec3 mean_rate() const { return n_ > 0 ? Vec3(sw_ / T(n_)) : Vec3::Zero(); }
  // The mean specific force over the window (the gravity check against the attitude).
  Vec3 mean_force() const { return n_ > 0 ? Vec3(sf_ / T(n_)) : Vec3::Zero(); }

  // Takes `dw` out of the rates the window holds, as if they had been added without it (the gyro
  // bias known once the leveling window that filled the detector ends).
  void remove_rate(const Vec3& dw) {
    for (int i = 0; i < n_; ++i) {
      w_[i] -= dw;
      r_[i] = w_[i].norm();
    }
    resum();
  }

  // The norms alone (std(|f|), |mean |f| - g|, mean |w|) of the last window added, without the
  // anchor of the still period's specific force: what the host's pass takes as still in walking
  // mode, and without a platform aid while no GNSS aids (a hand-held device sways at rest).
  bool quiet() const { return quiet_; }

  // Adds one sample; returns whether the window ending at it is still (false until it is full).
  bool add(const Vec3& f_b, const Vec3& w_b, T g) {
    const T a = f_b.norm(), r = w_b.norm();
    if (n_ == window_) {
      sa_ -= a_[pos_];
      sa2_ -= a_[pos_] * a_[pos_];
      sg_ -= r_[pos_];
      sf_ -= f_[pos_];
      sw_ -= w_[pos_];
    } else {
      ++n_;
    }
    a_[pos_] = a;
    r_[pos_] = r;
    f_[pos_] = f_b;
    w_[pos_] = w_b;
    sa_ += a;
    sa2_ += a * a;
    sg_ += r;
    sf_ += f_b;
    sw_ += w_b;
    pos_ = (pos_ + 1) % window_;
    if (pos_ == 0) resum();
    if (n_ < window_) return false;
    const T inv = T(1) / T(window_);
    const T mean_a = sa_ * inv;
    const T sd_a = std::sqrt(std::max(T(0), sa2_ * inv - mean_a * mean_a));
    const Vec3 mean_f = sf_ * inv;
    const bool quiet = sd_a < th_.accel_std_m_s2 && std::abs(mean_a - g) < th_.gravity_tol_m_s2 && sg_ * inv < th_.gyro_rad_s;
    if (quiet && !quiet_) {  // a still period begins
      f_start_ = mean_f;
      since_start_ = 0;
    }
    quiet_ = quiet;
    if (!quiet) return false;
    if (since_start_ < window_) ++since_start_;
    if ((mean_f - f_start_).norm() < th_.accel_change_m_s2) return true;
    // Within a window of the period's start its anchor follows the specific force (a device
    // settling into rest: a car pitching back after it braked); after that a change ends it.
    if (since_start_ >= window_) return false;
    f_start_ = mean_f;
    return true;
  }

 private:
  void resum() {
    sa_ = sa2_ = sg_ = T(0);
    sf_.setZero();
    sw_.setZero();
    for (int i = 0; i < n_; ++i) {
      sa_ += a_[i];
      sa2_ += a_[i] * a_[i];
      sg_ += r_[i];
      sf_ += f_[i];
      sw_ += w_[i];
    }
  }

  T a_[N] = {}, r_[N] = {};
  Vec3 f_[N], w_[N];
  int window_ = N, n_ = 0, pos_ = 0, since_start_ = 0;
  T sa_ = T(0), sa2_ = T(0), sg_ = T(0);
  Vec3 sf_ = Vec3::Zero(), sw_ = Vec3::Zero(), f_start_ = Vec3::Zero();
  bool quiet_ = false;
  StillThresholds<T> th_;
};

}  // namespace imunav::online
