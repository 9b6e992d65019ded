#include "imunav/analysis/allan_analysis.hpp"

#include "imunav/analysis/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace imunav::analysis {
namespace {

using nlohmann::json;

constexpr double kFlickerFactor = 0.664;  // sqrt(2 ln 2 / pi)

double clusters(const analysis::AllanPoint& p, double rate_hz) {
  const double m = p.tau_s * rate_hz;
  return m > 0 ? static_cast<double>(p.terms) / m : 0.0;
}

json nan_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

template <class F>
json axes_json(const std::array<AllanAxisFigures, 3>& a, F f) {
  return json::array({nan_null(f(a[0])), nan_null(f(a[1])), nan_null(f(a[2]))});
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

AllanAxisFigures allan_figures(const std::vector<double>& y, double rate_hz, const AllanOptions& opt) {
  AllanAxisFigures f;
  f.curve = analysis::overlapping_allan_deviation(y, rate_hz, analysis::allan_cluster_sizes(y.size(), opt.per_decade));
  std::vector<analysis::AllanPoint>& c = f.curve;
  c.erase(std::remove_if(c.begin(), c.end(), [](const analysis::AllanPoint& p) { return !(p.adev > 0); }), c.end());
  const std::size_t n = c.size();
  if (n < 3) return f;
  std::vector<double> lt(n), la(n), slope(n);
  for (std::size_t i = 0; i < n; ++i) {
    lt[i] = std::log(c[i].tau_s);
    la[i] = std::log(c[i].adev);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? n - 1 : i + 1;
    slope[i] = (la[b] - la[a]) / (lt[b] - lt[a]);
  }
  // Minimum over the points averaging at least minimum_clusters independent clusters (the noisy
  // long-tau points would bias it low).
  std::size_t imin = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (clusters(c[i], rate_hz) >= opt.minimum_clusters && c[i].adev < c[imin].adev) imin = i;
  f.bias_instability = c[imin].adev;
  f.bias_instability_coefficient = c[imin].adev / kFlickerFactor;
  f.tau_at_minimum_s = c[imin].tau_s;

  // White noise: the first (shortest-tau) run of consecutive points left of the minimum whose
  // slope is -1/2 within the tolerance (later runs may be the flank of a vibration bump).
  // Points are weighted by their number of independent clusters (the inverse variance of the
  // Allan variance estimate, up to a constant).
  double s = 0, sw = 0;
  for (std::size_t i = 0; i <= imin; ++i) {
    if (std::abs(slope[i] + 0.5) <= opt.slope_tolerance) {
      const double w = clusters(c[i], rate_hz);
      s += w * (la[i] + 0.5 * lt[i]);
      sw += w;
      ++f.noise_points;
    } else if (f.noise_points) {
      break;
    }
  }
  if (f.noise_points && sw > 0) {
    f.noise_density = std::exp(s / sw);
  } else {
    std::size_t best = 0;
    for (std::size_t i = 0; i <= imin; ++i)
      if (std::abs(slope[i] + 0.5) < std::abs(slope[best] + 0.5)) best = i;
    f.noise_density = std::exp(la[best] + 0.5 * lt[best]);
  }

  // Rate random walk: slope +1/2 right of the minimum, reliable points only. Any point bounds K
  // from above: ADEV(tau) >= K sqrt(tau / 3).
  s = 0;
  sw = 0;
  double ub = INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = clusters(c[i], rate_hz);
    if (w < 3) continue;
    ub = std::min(ub, c[i].adev * std::sqrt(3.0 / c[i].tau_s));
    if (i >= imin && w >= opt.min_clusters && std::abs(slope[i] - 0.5) <= opt.slope_tolerance) {
      s += w * (la[i] - 0.5 * lt[i]);
      sw += w;
      ++f.random_walk_points;
    }
  }
  if (f.random_walk_points && sw > 0) f.bias_random_walk = std::exp(s / sw) * std::sqrt(3.0);
  else if (std::isfinite(ub)) f.bias_random_walk_upper_bound = ub;
  // The minimum at the longest reliable averaging time: the curve may still fall, so the floor
  // is only an upper bound of the bias instability.
  f.minimum_at_edge = true;
  for (std::size_t i = imin + 1; i < n; ++i)
    if (clusters(c[i], rate_hz) >= opt.minimum_clusters) f.minimum_at_edge = false;
  return f;
}

AllanAnalysis analyse_allan(const std::vector<imunav::ImuSample>& imu, const AllanOptions& opt) {
  if (imu.size() < 100) throw std::invalid_argument("the Allan analysis needs at least 100 IMU samples, got " +
                                                    std::to_string(imu.size()));
  AllanAnalysis a;
  std::vector<double> dt;
  for (std::size_t i = 1; i < imu.size(); ++i) dt.push_back(imu[i].t - imu[i - 1].t);
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double med = sorted[sorted.size() / 2];
  if (!(med > 0)) throw std::invalid_argument("the Allan analysis: the IMU time stamps do not increase");
  for (double d : dt) a.gaps += d > 1.5 * med;
  a.rate_hz = 1.0 / med;
  a.samples = imu.size();
  a.duration_s = imu.back().t - imu.front().t;
  std::vector<double> y(imu.size());
  for (int axis = 0; axis < 3; ++axis) {
    for (std::size_t i = 0; i < imu.size(); ++i) y[i] = imu[i].w_s[axis];
    a.gyro[static_cast<std::size_t>(axis)] = allan_figures(y, a.rate_hz, opt);
    for (std::size_t i = 0; i < imu.size(); ++i) y[i] = imu[i].f_s[axis];
    a.accel[static_cast<std::size_t>(axis)] = allan_figures(y, a.rate_hz, opt);
  }
  return a;
}

nlohmann::json allan_preset_json(const AllanAnalysis& a, const std::string& name, const std::string& source) {
  json j;
  j["type"] = "imu";
  j["name"] = name;
  j["description"] = "Allan deviation figures of the static recording " + source;
  std::vector<std::string> notes = {
      "imunav allan: " + std::to_string(a.samples) + " samples at " + fmt(a.rate_hz) + " Hz over " +
          fmt(a.duration_s) + " s (" + std::to_string(a.gaps) + " gaps)",
      "noise_density: the -1/2 slope line at tau = 1 s; bias_instability: the minimum of the Allan deviation "
      "(the IEEE flicker coefficient is that / 0.664, see allan_report.json); bias_random_walk: the +1/2 slope "
      "line at tau = 3 s"};
  j["rate_hz"] = a.rate_hz;
  for (const bool gyro : {true, false}) {
    const auto& ax = gyro ? a.gyro : a.accel;
    const std::string p = gyro ? "gyro_" : "accel_";
    j[p + "noise_density"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.noise_density; });
    j[p + "bias_instability"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.bias_instability; });
    bool edge = false;
    for (const auto& f : ax) edge = edge || f.minimum_at_edge;
    if (edge)
      notes.push_back(p + "bias_instability: the Allan deviation still falls at the longest reliable averaging time on "
                          "some axis; the value is an upper bound (record longer)");
    bool rw = true;
    for (const auto& f : ax) rw = rw && std::isfinite(f.bias_random_walk);
    if (rw) {
      j[p + "bias_random_walk"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.bias_random_walk; });
    } else {
      std::string ub;
      for (const auto& f : ax)
        ub += (ub.empty() ? "" : ", ") +
              (std::isfinite(f.bias_random_walk) ? fmt(f.bias_random_walk) : "< " + fmt(f.bias_random_walk_upper_bound));
      notes.push_back(p + "bias_random_walk not observable in this recording (no +1/2 slope): [" + ub + "]");
    }
  }
  j["notes"] = notes;
  return j;
}

nlohmann::json allan_report_json(const AllanAnalysis& a) {
  json j;
  j["rate_hz"] = a.rate_hz;
  j["duration_s"] = a.duration_s;
  j["samples"] = a.samples;
  j["gaps"] = a.gaps;
  for (const bool gyro : {true, false}) {
    const auto& ax = gyro ? a.gyro : a.accel;
    json s;
    s["units"] = gyro ? json({{"adev", "rad/s"}, {"noise_density", "rad/s/sqrt(Hz)"}, {"bias_random_walk", "rad/s^2/sqrt(Hz)"}})
                      : json({{"adev", "m/s^2"}, {"noise_density", "m/s^2/sqrt(Hz)"}, {"bias_random_walk", "m/s^3/sqrt(Hz)"}});
    s["noise_density"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.noise_density; });
    s["noise_fit_points"] = {ax[0].noise_points, ax[1].noise_points, ax[2].noise_points};
    s["bias_instability"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.bias_instability; });
    s["bias_instability_coefficient"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.bias_instability_coefficient; });
    s["tau_at_minimum_s"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.tau_at_minimum_s; });
    s["minimum_at_edge"] = {ax[0].minimum_at_edge, ax[1].minimum_at_edge, ax[2].minimum_at_edge};
    s["bias_random_walk"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.bias_random_walk; });
    s["random_walk_fit_points"] = {ax[0].random_walk_points, ax[1].random_walk_points, ax[2].random_walk_points};
    s["bias_random_walk_upper_bound"] = axes_json(ax, [](const AllanAxisFigures& f) { return f.bias_random_walk_upper_bound; });
    json curve = json::object();
    json tau = json::array();
    for (const auto& p : ax[0].curve) tau.push_back(p.tau_s);
    curve["tau_s"] = tau;
    const char* names[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      json v = json::array();
      for (const auto& p : ax[static_cast<std::size_t>(i)].curve) v.push_back(p.adev);
      curve[names[i]] = v;
    }
    s["curve"] = curve;
    j[gyro ? "gyro" : "accel"] = s;
  }
  return j;
}

std::string allan_svg(const AllanAnalysis& a, bool gyro, const std::string& title) {
  const auto& ax = gyro ? a.gyro : a.accel;
  double tmin = INFINITY, tmax = 0, amin = INFINITY, amax = 0;
  for (const auto& f : ax)
    for (const auto& p : f.curve) {
      tmin = std::min(tmin, p.tau_s);
      tmax = std::max(tmax, p.tau_s);
      amin = std::min(amin, p.adev);
      amax = std::max(amax, p.adev);
    }
  Plot plot;
  plot.title = title;
  plot.note = "dashed: the -1/2 and +1/2 slope fits; circle: the minimum";
  plot.x_label = "averaging time tau (s)";
  plot.y_label = std::string("Allan deviation (") + (gyro ? "rad/s" : "m/s^2") + ")";
  plot.log_x = plot.log_y = true;
  plot.x_is_time = false;  // a few points per decade: drawn as they are
  plot.width = 760;
  plot.height = 500;
  if (!(tmax > tmin) || !(amax > amin) || !std::isfinite(tmin)) return render_svg_document(plot);  // "no data"
  // Whole decades about the curves; the fitted lines are clipped to them.
  plot.x_min = std::pow(10.0, std::floor(std::log10(tmin)));
  plot.x_max = std::pow(10.0, std::ceil(std::log10(tmax)));
  plot.y_min = std::pow(10.0, std::floor(std::log10(amin)));
  plot.y_max = std::pow(10.0, std::ceil(std::log10(amax)));
  const char* colors[3] = {"#d62728", "#2ca02c", "#1f77b4"};
  const char* names[3] = {"x axis", "y axis", "z axis"};
  std::vector<PlotSeries> fits, minima;
  for (std::size_t i = 0; i < 3; ++i) {
    const AllanAxisFigures& f = ax[i];
    PlotSeries curve{names[i], colors[i], {}, {}, PlotSeries::Style::Line};
    for (const auto& p : f.curve) {
      curve.x.push_back(p.tau_s);
      curve.y.push_back(p.adev);
    }
    plot.series.push_back(std::move(curve));
    // A fitted asymptote between two averaging times, inside the curves' span.
    auto fit = [&](double ta, double tb, auto fn) {
      ta = std::max(ta, tmin);
      tb = std::min(tb, tmax);
      if (!(tb > ta) || !(fn(ta) > 0) || !(fn(tb) > 0)) return;
      fits.push_back({"", colors[i], {ta, tb}, {fn(ta), fn(tb)}, PlotSeries::Style::Dashed});
    };
    if (std::isfinite(f.noise_density))
      fit(tmin, f.tau_at_minimum_s, [&](double t) { return f.noise_density / std::sqrt(t); });
    if (std::isfinite(f.bias_random_walk))
      fit(f.tau_at_minimum_s, tmax, [&](double t) { return f.bias_random_walk * std::sqrt(t / 3.0); });
    if (std::isfinite(f.tau_at_minimum_s))
      minima.push_back({"", colors[i], {f.tau_at_minimum_s}, {f.bias_instability}, PlotSeries::Style::Circles});
  }
  for (auto* v : {&fits, &minima}) plot.series.insert(plot.series.end(), v->begin(), v->end());
  return render_svg_document(plot);
}

}  // namespace imunav::analysis
