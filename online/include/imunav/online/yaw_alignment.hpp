// In-motion heading alignment from GNSS velocity.
//
// Before the heading is known the filter runs as a free-yaw strapdown system: its attitude is
// right in roll and pitch, its yaw arbitrary. Horizontal velocity increments of that system,
// a_k = dv_ins(k), and of the GNSS, b_k = dv_gnss(k), over the same intervals are related by
// the unknown yaw rotation: b_k = Rz(psi) a_k + e_k. The least-squares psi (2-D Procrustes)
// is psi = atan2(sum a_k x b_k, sum a_k . b_k); it needs no assumption about how the device
// is mounted, and turns and speed changes (both excite dv) make it better.
// Used by the online engine (engine.hpp) and by the host engine's passes.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace imunav::online {

// The shortest interval a pair of fixes spans (s): increments over about a second carry signal
// whatever the GNSS rate (at 10 Hz, 0.1 s increments are mostly the receiver's velocity noise).
// The host's passes, the online engine's alignment and its refit after the motion leveling all
// pair fixes this far apart.
inline constexpr double kMinPairSpacing_s = 0.9;
inline constexpr std::int64_t kMinPairSpacing_us = 900000;

template <typename T>
class YawFromVelocityIncrements {
 public:
  using Vec2 = Eigen::Matrix<T, 2, 1>;
  void add(const Vec2& dv_ins, const Vec2& dv_gnss) {
    cross_ += dv_ins.x() * dv_gnss.y() - dv_ins.y() * dv_gnss.x();
    dot_ += dv_ins.dot(dv_gnss);
    excitation_ += dv_gnss.squaredNorm();
    sq_a_ += dv_ins.squaredNorm();
    ++pairs_;
  }
  int pairs() const { return pairs_; }
  // sqrt(sum |b_k|^2), m/s: how much the velocity changed over the window.
  T excitation() const { return std::sqrt(excitation_); }
  T yaw() const { return std::atan2(cross_, dot_); }
  // 1-sigma of psi from the fit residual: sum |b - R a|^2 = sum|a|^2 + sum|b|^2 - 2 |(dot, cross)|
  // gives the noise per component sigma_e^2; psi is known to sigma_e^2 / sum |a|^2 (the
  // rotation's lever is the increments it rotates). The smaller of sum |a|^2 and sum |b|^2 is
  // taken: increments that are noise on one side (a hovering drone's GNSS velocity jitter
  // against an INS that barely moved) carry no yaw, however many pairs there are.
  T sigma_yaw() const {
    if (pairs_ < 2) return T(3.14159265358979323846);
    const T res = std::max(T(0), sq_a_ + excitation_ - T(2) * std::hypot(cross_, dot_));
    const T sigma_e2 = res / (T(2) * T(pairs_) - T(1));  // per component, 2n equations, 1 unknown
    return std::sqrt(sigma_e2 / std::max(std::min(sq_a_, excitation_), T(1e-12)));
  }
  void clear() { *this = YawFromVelocityIncrements(); }

 private:
  T cross_ = T(0), dot_ = T(0), excitation_ = T(0), sq_a_ = T(0);
  int pairs_ = 0;
};

// The circular mean of yaw angles (the free-yaw frame's yaw at the fixes along a chord, for the
// course alignment of fixes without velocity): mean = atan2(sum sin, sum cos); resultant =
// |sum| / n, 1 when all are equal, falling as they spread (cos 20 deg = 0.94 for +-20 deg).
template <typename T>
class MeanYaw {
 public:
  void start(T yaw) {
    c_ = std::cos(yaw);
    s_ = std::sin(yaw);
    n_ = 1;
  }
  void add(T yaw) {
    c_ += std::cos(yaw);
    s_ += std::sin(yaw);
    ++n_;
  }
  // Every yaw added so far turned by d (the frame they were taken in has turned).
  void turn(T d) {
    const T c = std::cos(d), s = std::sin(d);
    const T c0 = c_;
    c_ = c0 * c - s_ * s;
    s_ = s_ * c + c0 * s;
  }
  T mean_yaw() const { return std::atan2(s_, c_); }
  T resultant() const { return n_ > 0 ? std::hypot(c_, s_) / T(n_) : T(0); }

 private:
  T c_ = T(0), s_ = T(0);
  int n_ = 0;
};

}  // namespace imunav::online
