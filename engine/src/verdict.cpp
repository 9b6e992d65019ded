#include "imunav/engine/verdict.hpp"

#include "imunav/analysis/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace imunav::engine {
namespace {

// Thresholds. A consistent chi-square gate rejects about 1 % of good updates (its quantile);
// several times that says the model or the data is wrong. Kilometres of horizontal sigma mean the
// position is unknown; a hundred metres that it is a rough guess.
constexpr double kGnssGatedDegraded = 0.10;
constexpr double kGnssGatedFailed = 0.50;
constexpr double kMagGatedDegraded = 0.25;
constexpr double kAidGatedDegraded = 0.25;
constexpr double kCoverageDegraded = 0.80;
constexpr double kSigmaDegraded_m = 100.0;
constexpr double kSigmaFailed_m = 10000.0;
constexpr std::size_t kMinOffered = 5;  // fewer updates than this say nothing about a share

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// Updates the filter tried (fused, gated or failed numerically).
std::size_t offered(const StreamCounts& c) { return c.fused + c.gated + c.failed; }

struct Judge {
  std::vector<std::string> failed, degraded;
  void gated_share(const StreamCounts& c, const char* name, double degraded_at, double failed_at) {
    const std::size_t n = offered(c);
    if (n < kMinOffered) return;
    const double share = static_cast<double>(c.gated) / static_cast<double>(n);
    const std::string what = fmt("%.0f %% of the ", 100.0 * share) + name + " updates were rejected by the gate (" +
                             std::to_string(c.gated) + " of " + std::to_string(n) + ")";
    if (share > failed_at) failed.push_back(what);
    else if (share > degraded_at) degraded.push_back(what);
  }
};

}  // namespace

double gnss_coverage(const FuseSummary& s, double t_begin, double t_end) {
  if (!(t_end > t_begin)) return 0;
  std::vector<double> t;
  for (const Innovation& i : s.innovations)
    if (i.stream == EventStream::GnssPosition && !i.gated) t.push_back(i.t);
  if (t.empty()) return 0;
  std::vector<double> dt;
  for (std::size_t k = 1; k < t.size(); ++k) dt.push_back(t[k] - t[k - 1]);
  double reach = 1.0;
  if (!dt.empty()) {
    std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
    reach = std::min(2.0, 1.5 * dt[dt.size() / 2]);
  }
  double covered = 0, end = t_begin;  // union of [t_k - reach, t_k + reach] within the span
  for (double tk : t) {
    const double a = std::max(end, std::max(t_begin, tk - reach)), b = std::min(t_end, tk + reach);
    if (b > a) covered += b - a;
    end = std::max(end, b);
  }
  return covered / (t_end - t_begin);
}

Verdict judge_run(const FuseSummary& s, const RunHealth& h) {
  Judge j;
  if (h.nonfinite_cells > 0)
    j.failed.push_back("the filter's state became non-finite (" + std::to_string(h.nonfinite_cells) +
                       " output epochs)");
  j.gated_share(s.gnss_position, "GNSS position", kGnssGatedDegraded, kGnssGatedFailed);
  j.gated_share(s.gnss_velocity, "GNSS velocity", kGnssGatedDegraded, kGnssGatedFailed);
  j.gated_share(s.mag, "magnetometer", kMagGatedDegraded, 2.0);
  j.gated_share(s.zupt, "zero-velocity", kAidGatedDegraded, 2.0);
  j.gated_share(s.nhc, "vehicle-constraint", kAidGatedDegraded, 2.0);
  j.gated_share(s.steps, "step", kAidGatedDegraded, 2.0);
  const std::size_t resets = s.gnss_position.resets + s.gnss_velocity.resets + s.mag.resets;
  if (resets > std::max<std::size_t>(3, s.gnss_position.fused / 100))
    j.failed.push_back(std::to_string(resets) + " divergence resets: the filter had to restart from the fixes again and again");
  else if (resets > 0)
    j.degraded.push_back(std::to_string(resets) + " divergence reset" + (resets > 1 ? "s" : "") +
                         ": the filter restarted from a fix");
  const std::size_t numerical = s.gnss_position.failed + s.gnss_velocity.failed + s.mag.failed;
  if (numerical > 0) j.degraded.push_back(std::to_string(numerical) + " updates failed numerically");
  if (s.filter.covariance_repairs > 0)
    j.degraded.push_back(std::to_string(s.filter.covariance_repairs) + " covariance repairs");
  if (h.max_sigma_h_m > kSigmaFailed_m)
    j.failed.push_back(fmt("the horizontal 1-sigma reached %.0f km: the position is unknown", h.max_sigma_h_m / 1000));
  else if (h.max_sigma_h_m > kSigmaDegraded_m)
    j.degraded.push_back(fmt("the horizontal 1-sigma reached %.0f m", h.max_sigma_h_m));
  if (!has_geodetic_reference(s)) j.degraded.push_back(analysis::kNoGeodeticReference);
  if (s.gnss_position.fused == 0) {
    j.degraded.push_back("no GNSS position was fused: the position is dead reckoning only");
  } else {
    const double cover = gnss_coverage(s, h.t_begin, h.t_end);
    if (cover < kCoverageDegraded) j.degraded.push_back(fmt("GNSS covered %.0f %% of the recording", 100 * cover));
  }
  if (s.mag_judge.status == "disabled")
    j.degraded.push_back("magnetometer judged unusable and not fused (" + s.mag_judge.reasons.front() + ")");
  else if (s.mag_judge.status == "deweighted")
    j.degraded.push_back("magnetometer de-weighted (" + s.mag_judge.reasons.front() + ")");
  if (s.imu.saturated > 0) j.degraded.push_back(std::to_string(s.imu.saturated) + " IMU samples at the sensor's range");
  Verdict v;
  v.status = !j.failed.empty() ? "failed" : !j.degraded.empty() ? "degraded" : "ok";
  v.reasons = j.failed;
  v.reasons.insert(v.reasons.end(), j.degraded.begin(), j.degraded.end());
  return v;
}

}  // namespace imunav::engine
