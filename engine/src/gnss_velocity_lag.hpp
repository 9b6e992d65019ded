// How late the receiver's velocity is against the IMU (engine internal; the first step of the
// latency estimation, gnss_latency.hpp). A fix's velocity stamped t describes t - lag; between
// fixes the IMU alone integrates the velocity change exactly enough over a few seconds, so
//   v_fix(t_k) = V(t_k - lag) + c_w + n_k,
// V the inertial velocity of a forward pass (pass.hpp InertialVelocity), c_w one unknown offset
// per window of a few seconds (the integration's start and the slow drift of its biases), n_k
// white with the fix's 1-sigma; the windows are 3 s long, in three layouts shifted by 1 s whose
// sums are added (one layout's estimate moves with its phase). The lag minimises the weighted sum of squares over a grid, refined
// by the parabola through the best point and its neighbours. Only changes of the acceleration
// inside a window carry information (a constant acceleration shifts V by a constant, which the
// offset absorbs), which is why the filter's innovations see so little of a latency at near
// constant speed while this sees it at every turn, brake or step.
// The sum is divided by its reduced chi-square (the reported 1-sigmas may be off by a factor)
// before the likelihood-ratio test against lag 0. The IMU's errors make the residuals of
// neighbouring fixes correlated, so the 1-sigma is a jackknife over blocks of windows rather than
// the curvature's, and significance asks for both the test and |lag| > sqrt(threshold) sigma.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pass.hpp"

namespace imunav::engine {

struct VelocityLagEstimate {
  // no_velocity (none recorded) | too_few (fixes or windows of at least 3 fixes in 3 s: a
  // receiver reporting velocity more rarely than every second) | not_significant | significant
  std::string status = "no_velocity";
  double value_s = NAN;
  double sigma_s = NAN;            // delete-one-block jackknife (at least sigma_curvature_s)
  double sigma_curvature_s = NAN;  // from the curvature of the likelihood
  double gain = NAN;       // chi-square at lag 0 minus at value_s, after the reduced chi-square scaling
  double reduced_chi2 = NAN;
  std::size_t fixes = 0, windows = 0;
  bool at_edge = false;  // the best lag is at an end of the searched range
};

// `inertial` in time order (every IMU epoch of the pass), `fixes` in time order; lags searched
// in [lo_s, hi_s]; `threshold` the chi-square (1 dof) the gain must pass.
VelocityLagEstimate estimate_velocity_lag(const std::vector<InertialVelocity>& inertial,
                                          const std::vector<GnssVelocityFix>& fixes, double lo_s, double hi_s,
                                          double threshold);

}  // namespace imunav::engine
