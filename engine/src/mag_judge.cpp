#include "imunav/engine/mag_judge.hpp"

#include <algorithm>
#include <cstdio>
#include <functional>

#include "statistics.hpp"

namespace imunav::engine {
namespace {

constexpr double kRad = 180.0 / M_PI;
constexpr double kMadToSigma = 1.4826;  // 1-sigma of a normal distribution from its median absolute deviation
constexpr double kWmmSigma_ut = 0.3;    // WMM's field uncertainty per component, a few hundred nT

double mad_sigma(const std::vector<double>& v) {
  const double m = median(v);
  std::vector<double> d(v.size());
  std::transform(v.begin(), v.end(), d.begin(), [m](double x) { return std::abs(x - m); });
  return kMadToSigma * median(d);
}

// One window: its span [t0, t1) and the median of a value over its samples.
struct Window {
  double t0, t1, median;
};

// Median per window of `value` over the samples where it is finite; a window counts when at
// least 3 and half of its samples have a value.
std::vector<Window> windows_of(const std::vector<MagJudgeSample>& s, double window_s,
                               const std::function<double(const MagJudgeSample&)>& value) {
  std::vector<Window> out;
  std::vector<double> in;
  std::size_t i = 0;
  while (i < s.size()) {
    const double t0 = s[i].t, end = t0 + window_s;
    std::size_t n = 0;
    in.clear();
    for (; i < s.size() && s[i].t < end; ++i, ++n) {
      const double v = value(s[i]);
      if (std::isfinite(v)) in.push_back(v);
    }
    if (in.size() >= 3 && 2 * in.size() >= n) out.push_back({t0, i < s.size() ? s[i].t : end, median(in)});
  }
  return out;
}

std::vector<double> medians(const std::vector<Window>& w) {
  std::vector<double> out(w.size());
  std::transform(w.begin(), w.end(), out.begin(), [](const Window& x) { return x.median; });
  return out;
}

std::vector<double> window_medians(const std::vector<MagJudgeSample>& s, double window_s,
                                   const std::function<double(const MagJudgeSample&)>& value) {
  return medians(windows_of(s, window_s, value));
}

// Adds [t0, t1) to time-ordered spans, merged with the last one where they touch or overlap.
void add_span(std::vector<std::array<double, 2>>& spans, double t0, double t1) {
  if (!spans.empty() && t0 <= spans.back()[1]) {
    spans.back()[1] = std::max(spans.back()[1], t1);
    return;
  }
  spans.push_back({t0, t1});
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// 0 within the tolerance, 1 between the tolerance and the limit, 2 beyond the limit.
int grade(double deviation, double tolerance, double limit) { return deviation > limit ? 2 : deviation > tolerance ? 1 : 0; }

// Each check's grade and the field error it stands for (uT): what a de-weighted magnetometer's
// noise has to cover.
struct Checks {
  MagJudgement& j;
  int worst = 0;
  double error_ut = 0;
  void add(double deviation, double tolerance, double limit, double field_error_ut, const std::string& what) {
    const int g = grade(deviation, tolerance, limit);
    if (g > 0) j.reasons.push_back(what);
    if (g == 1) error_ut = std::max(error_ut, field_error_ut);
    worst = std::max(worst, g);
  }
};

// b_m = robust mean of m_b - R_nb^T m_n where the attitude is known; its 1-sigma per axis from
// the spread over the windows, the heading uncertainty of the reference and the WMM's.
void fit_bias(const std::vector<MagJudgeSample>& s, const Eigen::Vector3d& m_n, const imunav::MagConfig& c,
              MagJudgement& j) {
  std::vector<double> sigma_yaw;
  for (const MagJudgeSample& x : s)
    if (x.attitude_known) sigma_yaw.push_back(x.sigma_yaw);
  const double heading_term = m_n.head<2>().norm() * std::sin(std::min(1.0, median(sigma_yaw)));
  for (int a = 0; a < 3; ++a) {
    const std::vector<double> w = window_medians(s, c.judge_window_s, [&](const MagJudgeSample& x) {
      return x.attitude_known ? (x.m_b - x.q_nb.conjugate() * m_n)(a) : NAN;
    });
    if (w.size() < kMinWindows) return;
    j.bias_ut(a) = median(w);
    j.bias_sigma_ut(a) = std::sqrt(std::pow(mad_sigma(w), 2) + heading_term * heading_term + kWmmSigma_ut * kWmmSigma_ut);
  }
  j.bias_fitted = true;
}

}  // namespace

MagJudgement judge_magnetometer(const std::vector<MagJudgeSample>& samples, const Eigen::Vector3d& m_n,
                                bool location_known, const imunav::MagConfig& c) {
  MagJudgement j;
  j.location_known = location_known;
  j.wmm_magnitude_ut = m_n.norm();
  j.wmm_inclination_deg = inclination_deg(m_n, Eigen::Vector3d::UnitZ());
  fit_bias(samples, m_n, c, j);
  if (!j.bias_fitted) j.bias_ut.setZero();
  const Eigen::Vector3d b = j.bias_ut;
  const double declination = std::atan2(m_n.y(), m_n.x());
  const std::vector<Window> mag_w =
      windows_of(samples, c.judge_window_s, [&](const MagJudgeSample& s) { return (s.m_b - b).norm(); });
  const std::vector<double> mag = medians(mag_w);
  const std::vector<double> inc = window_medians(samples, c.judge_window_s, [&](const MagJudgeSample& s) {
    const Eigen::Vector3d down = s.attitude_known ? Eigen::Vector3d(s.q_nb.conjugate() * Eigen::Vector3d::UnitZ()) : s.down_b;
    return down.allFinite() ? inclination_deg(s.m_b - b, down) : NAN;
  });
  const std::vector<double> head = window_medians(samples, c.judge_window_s, [&](const MagJudgeSample& s) {
    if (!s.attitude_known || !(s.speed >= c.heading_min_speed_m_s)) return static_cast<double>(NAN);
    const Eigen::Vector3d m = s.q_nb * (s.m_b - b);  // the measured field in NED
    return std::remainder(declination - std::atan2(m.y(), m.x()), 2 * M_PI) * kRad;
  });
  j.magnitude_windows = mag.size();
  j.inclination_windows = location_known ? inc.size() : 0;
  j.heading_windows = head.size();
  Checks ch{j};
  const double horizontal_ut = m_n.head<2>().norm();
  if (mag.size() >= kMinWindows) {
    j.magnitude_ut = median(mag);
    j.magnitude_spread_pct = 100.0 * mad_sigma(mag) / j.magnitude_ut;
    ch.add(j.magnitude_spread_pct, c.magnitude_tolerance_pct, c.magnitude_limit_pct, 0.01 * j.magnitude_spread_pct * j.magnitude_ut,
           fmt("field magnitude varies by %.0f %% (1-sigma over the windows): an uncalibrated or disturbed magnetometer",
               j.magnitude_spread_pct));
    // With the place unknown, only the range of the Earth's field is a reference.
    const double ref = location_known ? j.wmm_magnitude_ut
                                      : std::max(kEarthFieldMin_ut, std::min(kEarthFieldMax_ut, j.magnitude_ut));
    const double pct = 100.0 * std::abs(j.magnitude_ut / ref - 1.0);
    ch.add(pct, c.magnitude_tolerance_pct, c.magnitude_limit_pct, std::abs(j.magnitude_ut - ref),
           location_known ? fmt("field magnitude %.1f uT against %.1f uT of the World Magnetic Model (%.0f %% off)",
                                j.magnitude_ut, j.wmm_magnitude_ut, pct)
                          : fmt("field magnitude %.1f uT, %.0f %% outside the range of the Earth's field (22-67 uT)",
                                j.magnitude_ut, pct));
  }
  if (j.inclination_windows >= kMinWindows) {
    j.inclination_deg = median(inc);
    const double d = std::abs(j.inclination_deg - j.wmm_inclination_deg);
    ch.add(d, c.inclination_tolerance_deg, c.inclination_limit_deg, j.wmm_magnitude_ut * std::sin(d / kRad),
           fmt("field inclination %.1f deg against %.1f deg of the World Magnetic Model (%.1f deg off)", j.inclination_deg,
               j.wmm_inclination_deg, d));
  }
  if (head.size() >= kMinWindows) {
    std::vector<double> a(head.size());
    std::transform(head.begin(), head.end(), a.begin(), [](double v) { return std::abs(v); });
    // The upper quartile: the error turns with the heading and its worst quarter is what a
    // long straight holds; a disturbance over less than a quarter of the windows does not count.
    std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(3 * a.size() / 4), a.end());
    j.heading_residual_deg = a[3 * a.size() / 4];
    ch.add(j.heading_residual_deg, c.heading_tolerance_deg, c.heading_limit_deg,
           horizontal_ut * std::tan(std::min(80.0, j.heading_residual_deg) / kRad),
           fmt("magnetic heading %.1f deg off the GNSS-aided heading (upper quartile of %.0f windows)", j.heading_residual_deg,
               static_cast<double>(head.size())));
  }
  if (j.magnitude_windows < kMinWindows) return j;  // not_judged: too little data
  // The filter's model needs the field at the place: without it neither the field, its
  // inclination nor the declination is known, and a field state started from the wrong one
  // turns the heading.
  if (!location_known) {
    j.reasons.push_back("the location is unknown (no GNSS fix, no reference in the configuration): the field of the "
                        "World Magnetic Model there is not known");
    ch.worst = 2;
  }
  j.status = ch.worst == 2 ? "disabled" : ch.worst == 1 ? "deweighted" : "used";
  // The windows off the model (the header): the magnitude against the recording's median (the
  // model's within the tolerance when used; a de-weighted one keeps its noise for its own offset),
  // the inclination against the model's.
  if (ch.worst < 2) {
    const double ref = j.magnitude_ut;
    std::vector<std::array<double, 2>> off;
    for (const Window& w : mag_w)
      if (100.0 * std::abs(w.median / ref - 1.0) > c.magnitude_tolerance_pct) off.push_back({w.t0, w.t1});
    // Where the reference pass gives the attitude, the whole vector: |m_b - b - R_nb^T m_n| against
    // the same share of |m_n| (a bias step moves the magnitude by what depends on the attitude, the
    // vector by all of it).
    for (const Window& w : windows_of(samples, c.judge_window_s, [&](const MagJudgeSample& s) {
           return s.attitude_known ? (s.m_b - b - s.q_nb.conjugate() * m_n).norm() : NAN;
         }))
      if (100.0 * w.median / j.wmm_magnitude_ut > c.magnitude_tolerance_pct) off.push_back({w.t0, w.t1});
    // The inclination only where the reference pass gives the attitude: the accelerometer's down
    // direction tilts by a/g under a steady acceleration (a car's 1 m/s^2 is 6 deg).
    if (location_known)
      for (const Window& w : windows_of(samples, c.judge_window_s, [&](const MagJudgeSample& s) {
             return s.attitude_known ? inclination_deg(s.m_b - b, s.q_nb.conjugate() * Eigen::Vector3d::UnitZ()) : NAN;
           }))
        if (std::abs(w.median - j.wmm_inclination_deg) > c.inclination_tolerance_deg) off.push_back({w.t0, w.t1});
    std::sort(off.begin(), off.end());
    for (const auto& w : off) add_span(j.excluded_s, w[0], w[1]);
  }
  // De-weighted: the error is systematic, the same over a window's samples, and the filter takes
  // each sample as independent; a noise of error * sqrt(samples per window) gives a window of
  // updates the information of one measurement as good as the error the judge found.
  if (ch.worst == 1) {
    const double span = samples.back().t - samples.front().t;
    const double per_window = span > 0 ? std::max(1.0, c.judge_window_s * static_cast<double>(samples.size() - 1) / span) : 1.0;
    j.noise_scale = std::max(1.0, ch.error_ut * std::sqrt(per_window) / c.noise_ut);
  }
  return j;
}

}  // namespace imunav::engine
