#include "gnss_correlation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "pass.hpp"
#include "run_start.hpp"
#include "statistics.hpp"

namespace imunav::engine {
namespace {

constexpr std::size_t kMinPairs = 100;  // fewer pairs at one fix interval: not estimated
constexpr double kWhiteRatio = 0.5;     // g(dt) above this: the fixes change as independent ones would
constexpr double kRiseSigmas = 4;       // g must rise by this many standard errors from dt to the long lag
constexpr double kClip = 25;            // a pair's squared change is clipped at this times its white value (outliers)

struct Lag {
  double g = NAN, se = NAN;
  std::size_t pairs = 0;
};

// g at lag m fix intervals: sum of the squared horizontal changes (fix change minus the
// trapezoid integral of the filter's velocity) over the sum of their white variances.
Lag variogram(const std::vector<GnssProbe>& p, std::size_t m, double dt) {
  Lag out;
  std::vector<double> u;
  double num = 0, den = 0;
  for (std::size_t k = 0; k + m < p.size(); ++k) {
    const double span = p[k + m].t - p[k].t;
    if (std::abs(span - m * dt) > 0.5 * dt) continue;  // a gap (or a dropped fix) inside
    Eigen::Vector2d moved = Eigen::Vector2d::Zero();
    for (std::size_t j = k; j < k + m; ++j)
      moved += 0.5 * (p[j].v_ned + p[j + 1].v_ned).head<2>() * (p[j + 1].t - p[j].t);
    const Eigen::Vector2d d = (p[k + m].z_ned - p[k].z_ned).head<2>() - moved;
    const double white = p[k].sigma_ned.head<2>().squaredNorm() + p[k + m].sigma_ned.head<2>().squaredNorm();
    if (!(white > 0) || !d.allFinite()) continue;
    const double d2 = std::min(d.squaredNorm(), kClip * white);
    num += d2;
    den += white;
    u.push_back(d2 / white);
  }
  out.pairs = u.size();
  if (u.size() < 2 || !(den > 0)) return out;
  out.g = num / den;
  double mean = 0;
  for (double x : u) mean += x;
  mean /= static_cast<double>(u.size());
  double var = 0;
  for (double x : u) var += (x - mean) * (x - mean);
  var /= static_cast<double>(u.size() - 1);
  // Overlapping pairs: about one independent pair per m.
  const double n_eff = std::max(1.0, static_cast<double>(u.size()) / static_cast<double>(m));
  out.se = std::sqrt(var / n_eff);
  return out;
}

void decide(const std::vector<GnssProbe>& p, GnssCorrelationEstimate& e) {
  e.status = "not_applied";
  if (p.size() < kMinPairs) {
    e.reason = "too few GNSS position updates in the window (" + std::to_string(p.size()) + ")";
    return;
  }
  const double dt = median_interval(p, [](const GnssProbe& x) { return x.t; });
  e.fix_interval_s = dt;
  if (!(dt > 0)) {
    e.reason = "no fix interval";
    return;
  }
  const Lag a = variogram(p, 1, dt), b = variogram(p, kLongLag, dt);
  e.pairs = a.pairs;
  e.lag_s[0] = dt;
  e.lag_s[1] = kLongLag * dt;
  e.ratio[0] = a.g;
  e.ratio[1] = b.g;
  e.ratio_sigma[0] = a.se;
  e.ratio_sigma[1] = b.se;
  char line[240];
  if (a.pairs < kMinPairs || b.pairs < kMinPairs / 2 || !std::isfinite(a.g) || !std::isfinite(b.g)) {
    e.reason = "too few pairs of consecutive fixes without a gap (" + std::to_string(a.pairs) + ")";
    return;
  }
  if (!(a.g + kRiseSigmas * a.se < kWhiteRatio)) {
    std::snprintf(line, sizeof line,
                  "white: the fix-to-fix changes are as large as independent errors of the reported accuracies "
                  "(ratio %.3f at %.2f s)",
                  a.g, dt);
    e.reason = line;
    return;
  }
  if (!(b.g - a.g > kRiseSigmas * std::hypot(a.se, b.se) && b.g > 2 * a.g)) {
    std::snprintf(line, sizeof line,
                  "the fix-to-fix changes are smaller than the reported accuracies say but do not grow with the lag "
                  "(ratio %.3f at %.2f s, %.3f at %.2f s): pessimistic accuracies, not correlated errors",
                  a.g, dt, b.g, kLongLag * dt);
    e.reason = line;
    return;
  }
  const double tau = kLongLag * dt;
  const double t_max = 0.25 * kCorrelationWindow_s;
  const double T = std::min(t_max, -tau / std::log(1.0 - std::min(b.g, 0.95)));
  e.correlation_s = T;
  if (!(T > 2 * dt)) {
    e.reason = "correlated over fewer than two fix intervals: nothing to correct";
    return;
  }
  const double r = std::exp(-dt / T);
  // Variance x (1 + r) / (2 (1 - r)), about T / dt: one correlation time of fixes then carries the
  // information of one independent fix. (The AR(1) long-run variance (1 + r) / (1 - r), about
  // 2T / dt, is right for the mean over many correlation times; a forward filter remembers less
  // than that, and with it the sigmas came out too large: error / sigma 0.62-0.72 forward on the
  // phone-highway drive, against 0.83-0.90 with this one.)
  e.noise_scale = std::sqrt((1 + r) / (2 * (1 - r)));
  e.status = "applied";
  e.reason = "significant";
}

}  // namespace

GnssCorrelationEstimate estimate_gnss_correlation(const imunav::Dataset& data, const imunav::Config& config) {
  const auto wall_start = std::chrono::steady_clock::now();
  GnssCorrelationEstimate e;
  if (!has_usable_gnss_inside_imu(data, config)) {
    e.status = "no_gnss";
    e.reason = "no usable GNSS fix inside the IMU time span";
    return e;
  }
  try {
    const imunav::Dataset w = gnss_window(data, config, kCorrelationWindow_s, 1.0);
    imunav::Config c = config;
    c.gnss.estimate_time_offset = false;
    c.gnss.estimate_correlation = false;
    c.smoother.enabled = false;
    FuseSummary start = count_inputs(w);
    InitialHeading heading;
    const Setup su = start_run(w, c, start, heading);
    std::vector<GnssProbe> probes;
    probes.reserve(w.gnss.size());
    FuseSummary scratch = start;
    Pass pass(w, c, su, scratch);
    pass.probe_gnss_into(&probes);
    pass.run(heading, nullptr, nullptr, false);
    decide(probes, e);
    e.window_s = w.imu.back().t - w.imu.front().t;
  } catch (const std::exception& ex) {
    e = GnssCorrelationEstimate{};
    e.status = "not_applied";
    e.reason = std::string("the estimation could not run on the window: ") + ex.what();
  }
  e.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return e;
}

}  // namespace imunav::engine
