#include "imunav/engine/platform.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

namespace imunav::engine {
namespace {

constexpr double kRad = 180.0 / M_PI;
constexpr double kMaxSigmaYaw_rad = 15.0 / kRad;  // the reference heading counts where it is this good
constexpr double kMaxStepIntervalSpread = 0.3;   // a cadence: std / mean of the step intervals below this
constexpr std::size_t kMinStepsPerWindow = 4;
constexpr double kMinWalkSpeed_m_s = 0.5;
constexpr double kHoverSpeed_m_s = 0.3;          // slower: stopped (a vehicle) or hovering
// The vehicle test reads the velocity's direction in the body: only where the reference pass knows
// the velocity to this share of the speed (a lateral error of that size is the vehicle limit's
// share). In and after GNSS gaps the free-inertial velocity wanders sideways: a car with three
// 30 s gaps in 131 s showed a median lateral share of 0.20 over all its samples.
constexpr double kMaxVelocitySigmaShare = 0.15;
constexpr double kWalkMaxSigmaV_m_s = 0.5;  // the walking test's speeds: known to this (or to the share)
// A land vehicle does not climb or descend steeply: a road's grade stays below ~25 % (14 deg),
// a multicopter takes off and lands vertically. This long at a path angle above kSteep_deg and
// a vertical speed above kSteepMin_m_s and kSteepSigmas of its 1-sigma, counted in runs of at
// least kSteepRun_s (a parked car's vertical velocity noise can cross the limit for a sample,
// not for a second), is not a land vehicle.
constexpr double kSteep_deg = 30.0;
constexpr double kSteepMin_m_s = 1.0;
constexpr double kSteepSigmas = 5.0;
constexpr double kSteepRun_s = 1.0;
constexpr double kMaxSteep_s = 3.0;
constexpr double kMinSlow_s = 10.0;              // the hover test needs this much slow time        // the walking direction is taken where faster

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}
double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

// Median interval of the track: the time one sample stands for.
double track_dt(const std::vector<TrackSample>& track) {
  std::vector<double> dt;
  for (std::size_t i = 1; i < track.size(); ++i) dt.push_back(track[i].t - track[i - 1].t);
  const double m = median(dt);
  return std::isfinite(m) ? m : 0.0;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[320];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

void vehicle_test(const std::vector<TrackSample>& track, const std::vector<double>& t_imu,
                  const std::vector<std::uint8_t>& still_imu, const imunav::PlatformConfig& c, PlatformDecision& d) {
  std::vector<Eigen::Vector3d> e_b, down_b;
  std::vector<double> direction_sigma;  // rad: of each v_b's direction, from the pass's yaw and velocity sigmas
  std::size_t slow = 0, slow_still = 0;
  const double dt = track_dt(track);
  double steep_s = 0, run_s = 0;
  for (const TrackSample& s : track) {
    const double v_d = std::abs(s.v_n.z()), v_h = s.v_n.head<2>().norm();
    const bool steep = v_d > kSteepMin_m_s && v_d > kSteepSigmas * s.sigma_vd && std::atan2(v_d, v_h) * kRad > kSteep_deg;
    const double before = run_s;
    run_s = steep ? run_s + dt : 0.0;
    if (run_s >= kSteepRun_s) steep_s += before < kSteepRun_s ? run_s : dt;  // the whole run once it counts
    if (s.heading_known && s.v_n.norm() < kHoverSpeed_m_s && !still_imu.empty()) {
      const std::size_t k = static_cast<std::size_t>(std::lower_bound(t_imu.begin(), t_imu.end(), s.t) - t_imu.begin());
      ++slow;
      slow_still += k < still_imu.size() && still_imu[k];
    }
    if (!s.heading_known || !(s.sigma_yaw < kMaxSigmaYaw_rad) || !(s.v_n.norm() > c.vehicle_min_speed_m_s)) continue;
    if (s.sigma_v > kMaxVelocitySigmaShare * s.v_n.head<2>().norm()) continue;
    const Eigen::Quaterniond q_bn = s.q_nb.conjugate();
    e_b.push_back((q_bn * s.v_n).normalized());
    const double sigma_dir_v = std::isfinite(s.sigma_v) ? s.sigma_v / s.v_n.head<2>().norm() : 0.0;  // NaN: not known
    direction_sigma.push_back(std::hypot(std::isfinite(s.sigma_yaw) ? s.sigma_yaw : 0.0, sigma_dir_v));
    down_b.push_back(q_bn * Eigen::Vector3d::UnitZ());
  }
  d.vehicle_moving_s = static_cast<double>(e_b.size()) * dt;
  d.slow_s = static_cast<double>(slow) * dt;
  d.slow_still_fraction = slow ? static_cast<double>(slow_still) / static_cast<double>(slow) : NAN;
  d.steep_s = steep_s;
  if (e_b.size() < 10) return;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& e : e_b) M += e * e.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  Eigen::Vector3d u = es.eigenvectors().col(2);  // eigenvalues ascending: the principal axis
  std::size_t along = 0;
  for (const Eigen::Vector3d& e : e_b) along += e.dot(u) > 0 ? 1 : 0;
  if (2 * along < e_b.size()) u = -u;
  d.forward_b = u;
  std::vector<double> lateral, roll;
  Eigen::Vector3d mean_down = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < e_b.size(); ++i) {
    lateral.push_back((e_b[i] - e_b[i].dot(u) * u).norm());
    mean_down += (down_b[i] - down_b[i].dot(u) * u).normalized();
  }
  d.lateral_ratio = median(lateral);
  // A vehicle's v_b seen through the pass's errors: |sin(beta + e)| with e ~ N(0, sigma) has a
  // median of 0.674 sigma at beta = 0 (half-normal), added to the limit, which it at most
  // doubles: beyond that the pass cannot tell a car from a platform that flies sideways.
  d.lateral_allowance = std::min(0.6745 * median(direction_sigma), c.vehicle_max_lateral_ratio);
  const Eigen::Vector3d e1 = mean_down.normalized(), e2 = u.cross(e1);
  for (const Eigen::Vector3d& dn : down_b) roll.push_back(std::atan2(dn.dot(e2), dn.dot(e1)));
  const double mid = median(roll);
  for (double& r : roll) r = std::abs(std::remainder(r - mid, 2 * M_PI)) * kRad;
  d.roll_p90_deg = quantile(roll, 0.9);
}

void walking_test(const std::vector<TrackSample>& track, const std::vector<Step>& steps, const std::vector<double>& t_imu,
                  const std::vector<std::uint8_t>& still_imu, const imunav::PlatformConfig& c, PlatformDecision& d) {
  if (t_imu.size() < 2) return;
  std::size_t moving = 0, cadenced = 0, is = 0, ik = 0, it = 0;
  std::vector<double> rates, speeds, offsets;
  for (double w0 = t_imu.front(); w0 + kWalkWindow_s <= t_imu.back(); w0 += kWalkWindow_s) {
    const double w1 = w0 + kWalkWindow_s;
    std::size_t n = 0, n_still = 0;
    for (; ik < t_imu.size() && t_imu[ik] < w1; ++ik, ++n) n_still += still_imu.empty() ? 0 : still_imu[ik];
    // The detector's period per step: the peak interval divided by the steps it missed in it.
    std::vector<double> iv;
    for (; is < steps.size() && t_imu[steps[is].k_peak] < w1; ++is)
      if (t_imu[steps[is].k_peak] >= w0) iv.push_back(steps[is].period_s);
    const std::size_t track_from = it;
    for (; it < track.size() && track[it].t < w1; ++it) {}
    if (n == 0 || 2 * n_still >= n) continue;
    ++moving;
    if (iv.size() < kMinStepsPerWindow) continue;
    double mean = 0, var = 0;
    for (double x : iv) mean += x / static_cast<double>(iv.size());
    for (double x : iv) var += (x - mean) * (x - mean) / static_cast<double>(iv.size());
    const double rate = 1.0 / mean;
    if (rate < kMinCadence_hz || rate > kMaxCadence_hz || std::sqrt(var) / mean > kMaxStepIntervalSpread) continue;
    ++cadenced;
    rates.push_back(rate);
    for (std::size_t j = track_from; j < it; ++j) {
      const TrackSample& s = track[j];
      if (!s.heading_known || !(s.sigma_yaw < kMaxSigmaYaw_rad)) continue;
      // Speed and direction only where the pass knows the velocity (a pass without GNSS for
      // minutes indoors reported a walker at 5.3 m/s).
      if (s.sigma_v > std::max(kWalkMaxSigmaV_m_s, kMaxVelocitySigmaShare * s.v_n.head<2>().norm())) continue;
      speeds.push_back(s.v_n.norm());
      if (s.v_n.head<2>().norm() < kMinWalkSpeed_m_s) continue;
      const Eigen::Vector3d x_n = s.q_nb * Eigen::Vector3d::UnitX();
      if (x_n.head<2>().norm() < 0.3) continue;  // x axis near the vertical: no direction
      const double a = std::atan2(x_n.y(), x_n.x()) - std::atan2(s.v_n.y(), s.v_n.x());
      offsets.push_back(std::abs(std::remainder(a, 2 * M_PI)) * kRad);
    }
  }
  d.walk_moving_s = static_cast<double>(moving) * kWalkWindow_s;
  if (moving == 0) return;
  d.cadence_fraction = static_cast<double>(cadenced) / static_cast<double>(moving);
  d.cadence_hz = median(rates);
  d.walk_speed_m_s = median(speeds);
  d.walk_axis_offset_deg = median(offsets);
}

}  // namespace

Eigen::Vector3d mount_from_forward_axis(const Eigen::Vector3d& u_b) {
  // C_vb = Rz(yaw) Ry(pitch) with C_vb u = e_x: Ry(pitch) u = Rz(-yaw) e_x, whose z is 0.
  const Eigen::Vector3d u = u_b.normalized();
  const double pitch = std::atan2(u.z(), u.x());
  const double yaw = std::atan2(-u.y(), std::hypot(u.x(), u.z()));
  return Eigen::Vector3d(0.0, pitch * kRad, yaw * kRad);
}

namespace {

PlatformDecision detect(const std::vector<TrackSample>& track, const std::vector<Step>& steps,
                        const std::vector<double>& t_imu, const std::vector<std::uint8_t>& still_imu,
                        const imunav::PlatformConfig& c) {
  PlatformDecision d;
  d.reference_pass = !track.empty();
  vehicle_test(track, t_imu, still_imu, c, d);
  walking_test(track, steps, t_imu, still_imu, c, d);
  const bool walk_moving = d.walk_moving_s >= c.min_moving_s;
  const bool cadence = walk_moving && d.cadence_fraction >= c.walking_min_fraction;
  if (cadence) {
    if (std::isfinite(d.walk_speed_m_s) && d.walk_speed_m_s >= c.walking_max_speed_m_s) {
      d.reason = fmt("a step-like cadence in %.0f %% of the moving windows, but at %.1f m/s: not walking", 100 * d.cadence_fraction,
                     d.walk_speed_m_s);
    } else if (!std::isfinite(d.walk_axis_offset_deg)) {
      d.reason = fmt("walking (a %.1f Hz step cadence in %.0f %% of the moving windows), but without a GNSS-aided "
                     "heading the device's x axis cannot be checked against the walking direction: no aid "
                     "(walking.enabled switches it on)", d.cadence_hz, 100 * d.cadence_fraction);
      return d;
    } else if (d.walk_axis_offset_deg >= c.walking_max_axis_offset_deg) {
      d.reason = fmt("walking (a %.1f Hz step cadence in %.0f %% of the moving windows), but the device's x axis is "
                     "%.0f deg off the walking direction (median): the step update would push the wrong way, no aid",
                     d.cadence_hz, 100 * d.cadence_fraction, d.walk_axis_offset_deg);
      return d;
    } else {
      d.mode = "walking";
      d.reason = fmt("walking: a %.1f Hz step cadence in %.0f %% of the moving windows, the device's x axis %.0f deg "
                     "(median) off the walking direction", d.cadence_hz, 100 * d.cadence_fraction, d.walk_axis_offset_deg);
      return d;
    }
  }
  if (d.vehicle_moving_s < c.min_moving_s) {
    if (d.reason.empty())
      d.reason = !d.reference_pass
                     ? "no GNSS-aided reference pass (no GNSS, or no heading), and no step cadence: no aid"
                     : fmt("too little motion to tell: %.0f s above %.1f m/s with a known heading (%.0f s needed), no "
                           "step cadence: no aid", d.vehicle_moving_s, c.vehicle_min_speed_m_s, c.min_moving_s);
    return d;
  }
  const bool straight = d.lateral_ratio < c.vehicle_max_lateral_ratio + d.lateral_allowance;
  const bool level = d.roll_p90_deg < c.vehicle_max_roll_deg;
  const bool stands = !(d.slow_s >= kMinSlow_s) || d.slow_still_fraction >= c.vehicle_min_still_fraction;
  const bool on_ground = d.steep_s < kMaxSteep_s;
  if (straight && level && stands && on_ground) {
    d.mode = "vehicle";
    d.reason = fmt("land vehicle: the velocity stays along one body axis (median lateral share %.3f) and the roll "
                   "about it within %.1f deg (90th percentile) over %.0f s of driving", d.lateral_ratio, d.roll_p90_deg,
                   d.vehicle_moving_s);
    return d;
  }
  const std::string why = !on_ground ? fmt("it climbs or descends steeply (%.0f s at more than %.0f deg and %.0f m/s "
                                            "vertical: a take-off or a landing)", d.steep_s, kSteep_deg, kSteepMin_m_s)
                          : !stands ? fmt("it hovers (slower than %.1f m/s for %.0f s, only %.0f %% of it still)", kHoverSpeed_m_s,
                                        d.slow_s, 100 * d.slow_still_fraction)
                          : !straight ? fmt("it moves sideways (median lateral share %.3f, a vehicle has below %.3f "
                                            "and %.3f for the reference pass's heading and velocity sigmas)",
                                          d.lateral_ratio, c.vehicle_max_lateral_ratio, d.lateral_allowance)
                                    : fmt("it banks (roll about the forward axis %.1f deg at the 90th percentile, a land "
                                          "vehicle has below %.1f)", d.roll_p90_deg, c.vehicle_max_roll_deg);
  d.reason = (d.reason.empty() ? std::string() : d.reason + "; ") + "not a land vehicle: " + why + ": no aid";
  return d;
}

}  // namespace

PlatformDecision detect_platform(const std::vector<TrackSample>& track, const std::vector<Step>& steps,
                                 const std::vector<double>& t_imu, const std::vector<std::uint8_t>& still_imu,
                                 const imunav::PlatformConfig& c) {
  PlatformDecision d = detect(track, steps, t_imu, still_imu, c);
  d.detected = d.mode;
  if (d.mode == "walking" && !c.walking_aid) {
    d.mode = "none";
    d.reason += "; the walking aid stays off (platform.walking_aid false)";
  } else if (d.mode == "walking") {
    d.reason += "; its step update runs only in GNSS outages longer than platform.walking_gnss_gap_s";
  }
  return d;
}

}  // namespace imunav::engine
