// The online engine's magnetometer judge (the host's magnitude and inclination tests,
// engine/src/mag_judge.cpp, sample by sample): the bias-corrected field in the navigation frame
// m_n against the model's field F at the site,
//   ratio = |m_n| / |F| - 1,   incl = inclination(m_n) - inclination(F),
// each averaged exponentially over Config::mag_judge_tau_s. Once the bias state has learnt the
// hard iron (its sigma below mag_judge_bias_sigma_uT; before, a mismatch is what that state is
// there to take up), beyond a limit the magnetometer is suspended until both are back within
// their tolerances.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "imunav/online/engine_types.hpp"

namespace imunav::online {

template <typename T>
class MagJudge {
 public:
  using Vec3 = fusion::Vec3<T>;

  // One sample at t_us; true while the magnetometer may be fused. A zero F (no model): true.
  bool add(std::int64_t t_us, const Vec3& m_n, const Vec3& F, T bias_sigma_uT, const Config<T>& c) {
    if (!(F.squaredNorm() > T(0))) return true;
    const T ratio = m_n.norm() / F.norm() - T(1);
    const T incl = std::atan2(m_n.z(), std::hypot(m_n.x(), m_n.y())) - std::atan2(F.z(), std::hypot(F.x(), F.y()));
    const T a = started_ ? std::min(T(1), T(t_us - t_us_) * T(1e-6) / c.mag_judge_tau_s) : T(1);
    ratio_ += a * (ratio - ratio_);
    incl_ += a * (incl - incl_);
    t_us_ = t_us;
    started_ = true;
    const T r = std::abs(ratio_), i = std::abs(incl_);
    if (ok_ && bias_sigma_uT < c.mag_judge_bias_sigma_uT &&
        (r > c.mag_magnitude_limit || i > c.mag_inclination_limit_rad))
      ok_ = false;
    else if (!ok_ && r < c.mag_magnitude_tolerance && i < c.mag_inclination_tolerance_rad)
      ok_ = true;
    return ok_;
  }

 private:
  bool ok_ = true, started_ = false;
  T ratio_ = T(0), incl_ = T(0);
  std::int64_t t_us_ = 0;
};

}  // namespace imunav::online
