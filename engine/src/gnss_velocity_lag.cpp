#include "gnss_velocity_lag.hpp"

#include <algorithm>
#include <cmath>

#include "statistics.hpp"

namespace imunav::engine {
namespace {

constexpr double kWindow_s = 3.0;        // an offset per this long (the IMU's drift over it is small)
constexpr std::size_t kMinPerWindow = 3;  // fixes a window needs to carry information about the lag
constexpr double kGapFactor = 3.0;       // a gap longer than this many fix intervals ends a window
constexpr double kStep_s = 0.005;        // grid step
constexpr std::size_t kMinFixes = 30;
constexpr std::size_t kLayouts = 3;      // window layouts, each shifted by kWindow_s / kLayouts
constexpr std::size_t kBlocks = 10;      // jackknife blocks of consecutive recording time
constexpr double kCap = 16.0;            // a fix's term is at most this times the median term

class Misfit {
 public:
  Misfit(const std::vector<InertialVelocity>& iv, const std::vector<GnssVelocityFix>& f, double lo, double hi)
      : iv_(iv), f_(f) {
    const double gap = kGapFactor * median_interval(f, [](const GnssVelocityFix& x) { return x.t; });
    // Windows of consecutive fixes on a grid of kWindow_s, in kLayouts layouts whose grids are
    // shifted by a fraction of a window (one layout alone moved the estimate by up to 0.04 s
    // with its phase on a simulated drive); every stamp minus any searched lag inside the IMU's span.
    t_first_ = f.front().t;
    span_ = f.back().t - t_first_;
    for (std::size_t layout = 0; layout < kLayouts; ++layout) {
      const double phase = kWindow_s * static_cast<double>(layout) / kLayouts;
      const auto cell = [&](std::size_t i) { return std::floor((f[i].t - t_first_ + phase) / kWindow_s); };
      std::size_t begin = 0;
      for (std::size_t i = 1; i <= f.size(); ++i) {
        const bool ends = i == f.size() || f[i].t - f[i - 1].t > gap || cell(i) != cell(begin);
        if (!ends) continue;
        if (i - begin >= kMinPerWindow && f[begin].t - hi >= iv.front().t && f[i - 1].t - lo <= iv.back().t)
          windows_.push_back({begin, i});
        begin = i;
      }
    }
    // Each fix's term is capped at kCap times the median term at lag 0 (an outlier, or a fix the
    // filter gated, counts as a few sigma, not as its square).
    const std::vector<double> terms = per_fix(0.0);
    if (!terms.empty()) cap_ = kCap * upper_median(terms);
  }

  // The weighted sum of squares of the fixes against V(t - lag) and each window's offset, per window.
  std::vector<double> per_window(double lag) const {
    std::vector<double> out, terms;
    for (const auto& w : windows_) {
      window_terms(w.first, w.second, lag, terms);
      double sum = 0;
      for (double x : terms) sum += std::min(x, cap_);
      out.push_back(sum);
    }
    return out;
  }
  std::vector<double> per_fix(double lag) const {
    std::vector<double> all, terms;
    for (const auto& w : windows_) {
      window_terms(w.first, w.second, lag, terms);
      all.insert(all.end(), terms.begin(), terms.end());
    }
    return all;
  }
  double operator()(double lag) const {
    double sum = 0;
    for (double c : per_window(lag)) sum += c;
    return sum;
  }

  std::size_t windows() const { return windows_.size(); }
  // The jackknife block of window w: by its start in the recording.
  std::size_t block(std::size_t w) const {
    const double u = span_ > 0 ? (f_[windows_[w].first].t - t_first_) / span_ : 0.0;
    return std::min(kBlocks - 1, static_cast<std::size_t>(u * kBlocks));
  }
  std::size_t fixes() const {  // in one layout's windows on average
    std::size_t n = 0;
    for (const auto& w : windows_) n += w.second - w.first;
    return n / kLayouts;
  }

 private:
  // The fixes [b, e) of one window: |v_k - V(t_k - lag) - mean|^2 / sigma_k^2, the mean weighted.
  void window_terms(std::size_t b, std::size_t e, double lag, std::vector<double>& terms) const {
    terms.clear();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double wsum = 0;
    std::vector<Eigen::Vector2d> r;
    for (std::size_t k = b; k < e; ++k) {
      r.push_back(f_[k].v_ne - inertial_at(f_[k].t - lag));
      const double w = 1.0 / (f_[k].sigma * f_[k].sigma);
      mean += w * r.back();
      wsum += w;
    }
    mean /= wsum;
    for (std::size_t k = b; k < e; ++k) terms.push_back((r[k - b] - mean).squaredNorm() / (f_[k].sigma * f_[k].sigma));
  }

  // V at t, linear between the IMU epochs (t inside their span by construction of the windows).
  Eigen::Vector2d inertial_at(double t) const {
    const auto it = std::lower_bound(iv_.begin(), iv_.end(), t, [](const InertialVelocity& a, double x) { return a.t < x; });
    if (it == iv_.begin()) return iv_.front().V.head<2>();
    if (it == iv_.end()) return iv_.back().V.head<2>();
    const InertialVelocity& a = *(it - 1);
    const InertialVelocity& b = *it;
    const double u = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
    return ((1 - u) * a.V + u * b.V).head<2>();
  }

  const std::vector<InertialVelocity>& iv_;
  const std::vector<GnssVelocityFix>& f_;
  std::vector<std::pair<std::size_t, std::size_t>> windows_;
  double cap_ = INFINITY;
  double t_first_ = 0, span_ = 0;
};

// The best lag of a cost sampled on the grid: the vertex of the parabola through the best point
// and its neighbours (the best point itself at an end of the grid); a its curvature.
struct GridMinimum {
  double lag = NAN, a = NAN;
  std::size_t best = 0;
  bool at_edge = false;
};

GridMinimum grid_minimum(const std::vector<double>& cost, double lo, double step) {
  GridMinimum m;
  for (std::size_t i = 1; i < cost.size(); ++i)
    if (cost[i] < cost[m.best]) m.best = i;
  m.lag = lo + step * static_cast<double>(m.best);
  m.at_edge = m.best == 0 || m.best + 1 == cost.size();
  if (m.at_edge) return m;
  const double y0 = cost[m.best - 1], y1 = cost[m.best], y2 = cost[m.best + 1];
  m.a = (y0 - 2 * y1 + y2) / (2 * step * step);  // cost ~ c + a (lag - vertex)^2
  if (m.a > 0) m.lag += step * (y0 - y2) / (2 * (y0 - 2 * y1 + y2));
  return m;
}

}  // namespace

VelocityLagEstimate estimate_velocity_lag(const std::vector<InertialVelocity>& inertial,
                                          const std::vector<GnssVelocityFix>& fixes, double lo_s, double hi_s,
                                          double threshold) {
  VelocityLagEstimate e;
  if (fixes.empty() || inertial.size() < 2) return e;
  e.status = "too_few";
  if (fixes.size() < kMinFixes) return e;
  const Misfit misfit(inertial, fixes, lo_s, hi_s);
  e.fixes = misfit.fixes();
  e.windows = misfit.windows();
  if (e.fixes < kMinFixes || e.windows < 2 * kBlocks * kLayouts) return e;
  const std::size_t n = static_cast<std::size_t>(std::floor((hi_s - lo_s) / kStep_s + 1e-9)) + 1;
  // per[i][w]: window w at grid lag i; block(w) by the window's start time.
  std::vector<std::vector<double>> per(n);
  for (std::size_t i = 0; i < n; ++i) per[i] = misfit.per_window(lo_s + kStep_s * static_cast<double>(i));
  std::vector<double> total(n, 0.0);
  std::vector<std::vector<double>> block(kBlocks, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t w = 0; w < e.windows; ++w) {
      total[i] += per[i][w];
      block[misfit.block(w)][i] += per[i][w];
    }
  const GridMinimum m = grid_minimum(total, lo_s, kStep_s);
  e.at_edge = m.at_edge;
  e.value_s = m.lag;
  // Two axes per fix, two offsets per window, one lag; every fix is counted once per layout, so
  // the summed cost is kLayouts times one layout's and its information kLayouts times too large.
  const double L = static_cast<double>(kLayouts);
  const double dof = 2.0 * L * static_cast<double>(e.fixes) - 2.0 * static_cast<double>(e.windows) - L;
  const double c_min = misfit(m.lag);
  e.reduced_chi2 = c_min / dof;
  e.gain = (misfit(0.0) - c_min) / (L * e.reduced_chi2);
  // The spread of the estimate without each block in turn (delete-one jackknife): the fixes'
  // residuals against an IMU integration are correlated inside a window and between neighbours,
  // which the curvature alone (sigma_curvature_s) takes for independent information.
  e.sigma_curvature_s = m.a > 0 ? std::sqrt(L * e.reduced_chi2 / m.a) : NAN;
  std::vector<double> loo;
  for (std::size_t b = 0; b < kBlocks; ++b) {
    std::vector<double> rest(n);
    for (std::size_t i = 0; i < n; ++i) rest[i] = total[i] - block[b][i];
    loo.push_back(grid_minimum(rest, lo_s, kStep_s).lag);
  }
  double mean = 0, ss = 0;
  for (double x : loo) mean += x / kBlocks;
  for (double x : loo) ss += (x - mean) * (x - mean);
  e.sigma_s = std::max(std::sqrt((kBlocks - 1.0) / kBlocks * ss), e.sigma_curvature_s);
  // Significant: the likelihood-ratio test passes and the lag is as many jackknife sigmas from 0
  // as the test's chi-square asks for.
  const bool lr = e.gain > threshold, z = std::abs(e.value_s) > std::sqrt(threshold) * e.sigma_s;
  e.status = lr && z && !e.at_edge ? "significant" : "not_significant";
  return e;
}

}  // namespace imunav::engine
