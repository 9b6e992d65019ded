// The magnetometer judge: is the magnetometer fit to steer the heading? A magnetometer reads
// the geomagnetic field plus whatever the platform adds (hard iron, soft iron, currents, steel
// nearby). The filter models it as m_b = R_nb^T m_n + b_m + noise with the field m_n known from
// the World Magnetic Model (WMM) and a constant bias b_m; a magnetometer outside that model
// passes the chi-square gate all the same (the field and bias states absorb it) and holds the
// heading wrong. The judge tests the model on the recording before the run trusts it:
//
//   bias         where the attitude is known without the magnetometer (a GNSS-aided pass: the
//                heading from GNSS), b_m is the robust mean of m_b - R_nb^T m_n (median per
//                window, then over windows): the hard iron, and the prior of the bias state;
//                without that attitude b_m = 0.
//   magnitude    |m_b - b_m| is the same in every attitude: its median over windows against
//                |m_n| (relative deviation), and its spread over windows (1.4826 MAD / median:
//                a hard or soft iron on a turning platform makes it vary); with the location
//                unknown only the spread and the range of the Earth's field (22..67 uT) are
//                reported, and the magnetometer is disabled: the filter needs the field there.
//   inclination  the angle of m_b - b_m below the horizontal, asin(m . d_b / |m|), d_b the down
//                direction in body axes (from the attitude, else from the accelerometer while it
//                measures gravity only), against the WMM inclination.
//   heading      while moving with the attitude known, the tilt-compensated heading of
//                m_b - b_m with the WMM declination minus the filter's: the heading error the
//                magnetometer would impose; the upper quartile over windows of the absolute
//                window medians (a soft iron gives a residual that turns with the heading, and
//                its worst quarter is what a long straight holds).
//
// A short disturbance (a steel bridge, a passing lorry) moves fewer than a quarter of the windows
// and does not change the decision; the gate handles it, and the windows it moves are cut out
// (below). A longer one that the filter would absorb into its field and bias states (a motor current switched on at take-off, a phone put
// down near a speaker) is cut out: a used or de-weighted magnetometer is not fused in the windows
// whose magnitude (bias removed) is off the recording's median (the model's, for a magnetometer
// that is used) by more than the magnitude tolerance, whose vector m_b - b_m - R_nb^T m_n, where
// the reference pass gives the attitude, is longer than that share of |m_n| (a bias step moves
// the magnitude by an amount that turns with the attitude, the vector by all of it), or whose
// inclination, where the reference pass gives the attitude, is off by more than the inclination
// tolerance (excluded_s). Within the tolerances the magnetometer is
// used, between a tolerance and its limit de-weighted, beyond a limit disabled; a check with
// fewer than kMinWindows windows is not made. De-weighted, the error is systematic (the same over
// the samples of a window) while the filter takes every sample as independent: its noise becomes
// e * sqrt(samples per window), e the field error (uT) the worst check found, so that a window of
// updates carries the information of one measurement as good as the judge found it.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "imunav/base/config.hpp"

namespace imunav::engine {

// One magnetometer sample as the judge sees it.
struct MagJudgeSample {
  double t = 0;
  Eigen::Vector3d m_b = Eigen::Vector3d::Zero();  // measured field, body axes (uT)
  // Attitude known without the magnetometer (GNSS-aided, heading 1-sigma sigma_yaw), NED.
  bool attitude_known = false;
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  double sigma_yaw = NAN;  // rad
  double speed = 0;        // m/s
  // Down in body axes from the accelerometer when it measured gravity only around t, else NaN.
  Eigen::Vector3d down_b = Eigen::Vector3d::Constant(NAN);
};

struct MagJudgement {
  std::string status = "not_judged";  // used | deweighted | disabled | not_judged (mag.judge false, no data)
  double noise_scale = 1.0;           // multiplies mag.noise_ut (de-weighted: > 1)
  bool location_known = true;
  double magnitude_ut = NAN, wmm_magnitude_ut = NAN, magnitude_spread_pct = NAN;
  double inclination_deg = NAN, wmm_inclination_deg = NAN;
  double heading_residual_deg = NAN;  // upper quartile over windows of |window median|
  bool bias_fitted = false;
  Eigen::Vector3d bias_ut = Eigen::Vector3d::Zero();        // b_m, body axes
  Eigen::Vector3d bias_sigma_ut = Eigen::Vector3d::Zero();  // its 1-sigma (prior of the bias state)
  std::size_t magnitude_windows = 0, inclination_windows = 0, heading_windows = 0;
  // Time spans [t0, t1) of the windows off the model, merged, in time order: not fused there.
  std::vector<std::array<double, 2>> excluded_s;
  double excluded_total_s() const {
    double s = 0;
    for (const auto& e : excluded_s) s += e[1] - e[0];
    return s;
  }
  std::vector<std::string> reasons;   // one sentence per check outside its tolerance
};

constexpr std::size_t kMinWindows = 3;
// The Earth's surface field lies within these (WMM: South Atlantic anomaly .. near the poles).
constexpr double kEarthFieldMin_ut = 22.0, kEarthFieldMax_ut = 67.0;

// Inclination (dip) of a field vector below the horizontal, deg, given the down direction.
inline double inclination_deg(const Eigen::Vector3d& m, const Eigen::Vector3d& down) {
  return std::asin(std::max(-1.0, std::min(1.0, m.dot(down) / (m.norm() * down.norm())))) * 180.0 / M_PI;
}

// The judgement of `samples` (in time order) against the WMM field `field_ned_ut` at the
// recording's place (location_known false: the place is unknown, the field is no reference).
MagJudgement judge_magnetometer(const std::vector<MagJudgeSample>& samples, const Eigen::Vector3d& field_ned_ut,
                                bool location_known, const imunav::MagConfig& config);

}  // namespace imunav::engine
