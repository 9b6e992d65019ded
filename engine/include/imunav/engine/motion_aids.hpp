// Motion aids that need no extra sensor: when is the device still (ZUPT / ZARU), and where
// are the steps of a walker (pedestrian dead reckoning). Both look at the IMU samples in the
// body frame only; the measurement models are in fusion/measurements/ (zero_velocity.hpp,
// zero_angular_rate.hpp, pedestrian_velocity.hpp), the engine applies them (engine/src/updates.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"

namespace imunav::engine {

// Still detector over the trailing window of n = max(2, round(window_s fs)) samples ending at k:
//   still_k  <=>  std(|f|) < accel_std,  | mean(|f|) - g | < accel_gravity_tol,  mean(|w|) < gyro
// (samples before the first full window are not still). mean_w_b: the window-mean rate (rad/s),
// what the ZARU measures as the gyro bias; mean_f_b: the window-mean specific force, which the
// engine also compares with the gravity its attitude predicts (a smooth constant acceleration
// has |f| ~ g and no rotation, but tilts f away from gravity).
struct StillDetection {
  std::vector<std::uint8_t> still;
  std::vector<Eigen::Vector3d> mean_w_b, mean_f_b;
  std::size_t window = 0;  // samples
};
StillDetection detect_still(const std::vector<Eigen::Vector3d>& f_b, const std::vector<Eigen::Vector3d>& w_b,
                            double fs, double g, const imunav::ZuptConfig& c);
// The same on samples in sensor axes, R_bs rotating them to the body: the norms do not depend on
// the axes and the means are rotated, so nothing is copied. The rate test is on |w - w0_s|, w0_s
// the gyro's zero-rate offset in sensor axes (the leveling window's mean rate): a consumer gyro's
// offset of a few deg/s would otherwise keep the device from ever looking still. mean_w_b stays
// the raw mean (the ZARU measures the offset).
StillDetection detect_still(const std::vector<imunav::ImuSample>& imu, const Eigen::Matrix3d& R_bs, double fs, double g,
                            const imunav::ZuptConfig& c, const Eigen::Vector3d& w0_s = Eigen::Vector3d::Zero());

// One detected step. h = s - b with s the trailing moving average of |f| over smoothing_s and
// b over 1 s (gravity and accelerometer scale drop out): a step starts when h rises above
// peak_threshold and ends when it falls back below 0 at sample k (when it is known and
// applied); its peak k_peak is the largest s in between. Peaks closer than min_step_interval_s
// to the previous one are not steps. The period is the peak-to-peak interval divided by
// round(interval / T) with T a running mean of the step period (steps the detector missed),
// and T itself after an interval above max_step_interval_s (the first step after a pause; T
// starts at max_step_interval_s / 2). The length is Weinberg's K (smax - smin)^(1/4) with smin
// the smallest s since the previous peak, or the fixed step_length_m.
struct Step {
  std::size_t k = 0, k_peak = 0;
  double period_s = 0, length_m = 0;
  double speed() const { return length_m / period_s; }
};
std::vector<Step> detect_steps(const std::vector<Eigen::Vector3d>& f_b, const std::vector<double>& t, double fs,
                               double g, const imunav::WalkingConfig& c);
// The same on samples in any axes (it looks at |f| only) with their own time stamps.
std::vector<Step> detect_steps(const std::vector<imunav::ImuSample>& imu, double fs, double g,
                               const imunav::WalkingConfig& c);

}  // namespace imunav::engine
