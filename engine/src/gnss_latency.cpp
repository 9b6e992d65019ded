#include "gnss_latency.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <string>
#include <vector>

#include "gnss_velocity_lag.hpp"
#include "imunav/fusion/chi_square.hpp"
#include "pass.hpp"
#include "run_start.hpp"
#include "statistics.hpp"

namespace imunav::engine {
namespace {

// The passes search [-kNegativeFraction * max, max]: a little below zero, so that a receiver
// without latency finds its best offset near 0 rather than at the edge of the range.
constexpr double kNegativeFraction = 0.25;
constexpr int kRefinements = 2;         // parabolic steps after the coarse grid
constexpr double kResolution_s = 0.002;  // a refinement moving less than this stops
constexpr std::size_t kMinUpdates = 20;  // fewer compared updates: not estimated

// One candidate offset: the score of every fix's position (2i) and velocity (2i + 1) update,
// NaN where that update was not made in this pass.
struct Candidate {
  double tau = 0;
  std::vector<double> score;
  std::vector<char> gated;
};

// The candidates of one search: with velocity_lag_s NaN the velocity moves with the position
// (both scored); with it given, the velocity is held at that lag behind its stamp whatever the
// position offset, and only the position updates are scored.
class Search {
 public:
  Search(imunav::Dataset& window, const imunav::Config& config, const Setup& su, const FuseSummary& start,
         const InitialHeading& heading, double velocity_lag_s = NAN)
      : w_(window), config_(config), su_(su), start_(start), heading_(heading), fixes_(window.gnss),
        velocity_lag_s_(velocity_lag_s) {}

  // Runs a forward pass with the fixes moved by tau (and probes, when given); returns its index
  // in candidates().
  std::size_t evaluate(double tau, std::vector<InertialVelocity>* inertial = nullptr,
                       std::vector<GnssVelocityFix>* velocities = nullptr) {
    w_.gnss = fixes_;
    apply_gnss_delays(w_.gnss, tau, std::isfinite(velocity_lag_s_) ? velocity_lag_s_ - tau : 0.0);
    std::vector<GnssScore> rec;
    rec.reserve(2 * w_.gnss.size());
    FuseSummary scratch = start_;
    Pass pass(w_, config_, su_, scratch);
    pass.score_gnss_into(&rec);
    if (inertial) pass.probe_velocity_into(inertial, velocities);
    pass.run(heading_, nullptr, nullptr, false);
    Candidate c;
    c.tau = tau;
    c.score.assign(2 * w_.gnss.size(), NAN);
    c.gated.assign(2 * w_.gnss.size(), 0);
    for (const GnssScore& s : rec) {
      if (s.velocity && std::isfinite(velocity_lag_s_)) continue;
      const std::size_t key = 2 * s.fix + (s.velocity ? 1 : 0);
      const double gate = s.dof == 3 ? su_.gate_gnss : su_.gate_gnss_h;
      c.score[key] = s.log_det_S + std::min(s.nis, gate);
      c.gated[key] = s.gated ? 1 : 0;
    }
    cand_.push_back(std::move(c));
    return cand_.size() - 1;
  }

  // Every candidate's score summed over the updates all candidates made.
  std::vector<double> nll(std::size_t* updates = nullptr) const {
    std::vector<double> out(cand_.size(), 0.0);
    std::size_t n = 0;
    for (std::size_t key = 0; key < 2 * fixes_.size(); ++key) {
      bool common = true;
      for (const Candidate& c : cand_) common = common && std::isfinite(c.score[key]);
      if (!common) continue;
      ++n;
      for (std::size_t i = 0; i < cand_.size(); ++i) out[i] += cand_[i].score[key];
    }
    if (updates) *updates = n;
    return out;
  }

  std::size_t gated(std::size_t i) const {
    std::size_t n = 0;
    for (std::size_t key = 0; key < 2 * fixes_.size(); ++key) {
      bool common = true;
      for (const Candidate& c : cand_) common = common && std::isfinite(c.score[key]);
      if (common && cand_[i].gated[key]) ++n;
    }
    return n;
  }

  const std::vector<Candidate>& candidates() const { return cand_; }
  bool evaluated(double tau) const {
    for (const Candidate& c : cand_)
      if (std::abs(c.tau - tau) < kResolution_s) return true;
    return false;
  }

 private:
  imunav::Dataset& w_;
  const imunav::Config& config_;
  const Setup& su_;
  const FuseSummary& start_;
  const InitialHeading& heading_;
  const std::vector<imunav::GnssSample> fixes_;  // as recorded
  const double velocity_lag_s_;
  std::vector<Candidate> cand_;
};

// The parabola through the best evaluated offset and its neighbours on either side: its vertex
// and its curvature a (NLL = a (tau - vertex)^2 + c). False when the best is at an end or the
// three points are not convex.
struct Parabola {
  double vertex = NAN, a = NAN;
  std::size_t best = 0;
  bool interior = false;
};

Parabola fit(const std::vector<Candidate>& cand, const std::vector<double>& nll) {
  std::vector<std::size_t> order(cand.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return cand[x].tau < cand[y].tau; });
  std::size_t b = 0;
  for (std::size_t i = 1; i < order.size(); ++i)
    if (nll[order[i]] < nll[order[b]]) b = i;
  Parabola p;
  p.best = order[b];
  if (b == 0 || b + 1 == order.size()) return p;
  const double x0 = cand[order[b - 1]].tau, x1 = cand[order[b]].tau, x2 = cand[order[b + 1]].tau;
  const double y0 = nll[order[b - 1]], y1 = nll[order[b]], y2 = nll[order[b + 1]];
  // Newton form: y = y0 + s01 (x - x0) + a (x - x0)(x - x1).
  const double s01 = (y1 - y0) / (x1 - x0), s12 = (y2 - y1) / (x2 - x1);
  p.a = (s12 - s01) / (x2 - x0);
  if (!(p.a > 0)) return p;
  const double slope1 = s01 + p.a * (x1 - x0);
  p.vertex = x1 - slope1 / (2 * p.a);
  p.interior = true;
  return p;
}

void search(Search& s, double lo, double hi) {
  for (int i = 0; i <= 4; ++i) {  // lo, 0, max/3, 2max/3, max
    const double tau = i == 0 ? lo : (i - 1) * hi / 3.0;
    if (!s.evaluated(tau)) s.evaluate(tau);
  }
  for (int r = 0; r < kRefinements; ++r) {
    const Parabola p = fit(s.candidates(), s.nll());
    if (!p.interior) return;
    double next = std::clamp(p.vertex, lo, hi);
    double nearest = INFINITY;
    for (const Candidate& c : s.candidates()) nearest = std::min(nearest, std::abs(c.tau - next));
    if (nearest < kResolution_s) {
      if (r > 0) return;
      // The first parabola, through points max/3 apart, put its vertex on the best grid point: a
      // likelihood that is no parabola over that range looks like one centred there (it stopped at
      // max/3, 0.133 s, on five simulated drives 0.15 s late). One more point, max/12 toward the
      // lower neighbour, gives the refinements a parabola of the best point's own neighbourhood.
      const std::vector<double> nll = s.nll();
      const std::vector<Candidate>& cand = s.candidates();
      double below = INFINITY, above = INFINITY;  // NLL of the nearest points on either side
      double d_below = INFINITY, d_above = INFINITY;
      for (std::size_t i = 0; i < cand.size(); ++i) {
        const double d = cand[i].tau - cand[p.best].tau;
        if (d < 0 && -d < d_below) d_below = -d, below = nll[i];
        if (d > 0 && d < d_above) d_above = d, above = nll[i];
      }
      next = cand[p.best].tau + (below < above ? -hi : hi) / 12.0;
      if (s.evaluated(next)) return;
    }
    s.evaluate(next);
  }
}

void decide(const Search& s, const imunav::Config& config, double hi, GnssLatencyEstimate& e) {
  const std::vector<double> nll = s.nll(&e.updates);
  e.passes = s.candidates().size();
  if (e.updates < kMinUpdates) {
    e.status = "not_applied";
    e.reason = "too few GNSS updates in the window (" + std::to_string(e.updates) + ")";
    return;
  }
  const Parabola p = fit(s.candidates(), nll);
  std::size_t zero = 0;
  for (std::size_t i = 0; i < s.candidates().size(); ++i)
    if (s.candidates()[i].tau == 0.0) zero = i;
  const Candidate& best = s.candidates()[p.best];
  e.value_s = best.tau;
  e.sigma_s = p.interior ? 1.0 / std::sqrt(p.a) : NAN;  // NLL = -2 ln L: the Fisher information is a
  e.nll_gain = nll[zero] - nll[p.best];
  e.threshold = fusion::chi_square_quantile<double>(1, 1.0 - config.gnss.time_offset_p_value);
  e.gated_at_zero = s.gated(zero);
  e.gated_at_value = s.gated(p.best);
  e.status = "not_applied";
  if (!(e.nll_gain > e.threshold))
    e.reason = "not significant: no latency the likelihood can tell from 0";
  else if (best.tau <= 0)
    e.reason = "the best offset is negative (fixes stamped early: the IMU time may lag the GNSS time)";
  else if (best.tau >= hi || !p.interior)
    e.reason = "the best offset is at the end of the search (gnss.time_offset_max_s): the latency may be larger";
  else if (e.gated_at_value > e.gated_at_zero)
    e.reason = "more GNSS updates gated with the offset than without";
  else {
    e.status = "applied";
    e.reason = "significant";
  }
}

}  // namespace

std::size_t apply_gnss_delays(std::vector<imunav::GnssSample>& gnss, double offset_s, double velocity_lag_s) {
  std::size_t dropped = 0;
  if (velocity_lag_s != 0) {
    std::vector<std::size_t> with_v;  // the fixes with a horizontal velocity, in time order
    for (std::size_t i = 0; i < gnss.size(); ++i)
      if (has_horizontal_velocity(gnss[i])) with_v.push_back(i);
    const double median_dt = median_interval(with_v, [&](std::size_t i) { return gnss[i].t; });
    const double max_gap = with_v.size() > 1 ? 3.0 * median_dt : 0.0;
    const std::vector<imunav::GnssSample> as_recorded = gnss;
    for (std::size_t j = 0; j < with_v.size(); ++j) {
      imunav::GnssSample& g = gnss[with_v[j]];
      const double t = as_recorded[with_v[j]].t + velocity_lag_s;
      // The pair (a, b) of consecutive velocities around t (the lag may span several fixes).
      const auto after = std::lower_bound(with_v.begin(), with_v.end(), t,
                                          [&](std::size_t i, double x) { return as_recorded[i].t < x; });
      const bool inside = after != with_v.end() && after != with_v.begin();
      const imunav::GnssSample* va = inside ? &as_recorded[*(after - 1)] : nullptr;
      const imunav::GnssSample* vb = inside ? &as_recorded[*after] : nullptr;
      if (!inside || vb->t - va->t > max_gap) {
        g.v_ned.setConstant(NAN);
        g.s_acc_m_s = NAN;
        ++dropped;
        continue;
      }
      const double u = (t - va->t) / (vb->t - va->t);
      g.v_ned = (1 - u) * va->v_ned + u * vb->v_ned;  // vd NaN stays NaN
      g.s_acc_m_s = std::max(va->s_acc_m_s, vb->s_acc_m_s);
    }
  }
  for (imunav::GnssSample& g : gnss) g.t -= offset_s;
  return dropped;
}

namespace {

// The velocity's lag, and the extra lag behind the applied position offset that fuse() applies
// (gnss.velocity_lag_s): 0 unless it is significant and more than 3 sigma from that offset.
void decide_velocity_lag(const VelocityLagEstimate& v, GnssLatencyEstimate& e) {
  e.velocity_status = v.status;
  e.velocity_value_s = v.value_s;
  e.velocity_sigma_s = v.sigma_s;
  e.velocity_gain = v.gain;
  e.velocity_fixes = v.fixes;
  e.velocity_lag_s = 0;
  if (v.status != "significant") return;
  const bool position = e.status == "applied";
  const double offset = position ? e.value_s : 0.0;
  const double sigma = std::hypot(v.sigma_s, position && std::isfinite(e.sigma_s) ? e.sigma_s : 0.0);
  if (std::abs(v.value_s - offset) > 3 * sigma) e.velocity_lag_s = v.value_s - offset;
}

}  // namespace

GnssLatencyEstimate estimate_gnss_latency(const imunav::Dataset& data, const imunav::Config& config) {
  const auto wall_start = std::chrono::steady_clock::now();
  GnssLatencyEstimate e;
  const double hi = config.gnss.time_offset_max_s, lo = -kNegativeFraction * hi;
  if (!has_usable_gnss_inside_imu(data, config)) {
    e.status = "no_gnss";
    e.reason = "no usable GNSS fix inside the IMU time span to estimate a latency from";
    return e;
  }
  try {
    imunav::Dataset w = gnss_window(data, config, config.gnss.time_offset_window_s, hi + 1.0);
    imunav::Config c = config;
    c.gnss.estimate_time_offset = false;
    c.smoother.enabled = false;
    FuseSummary start = count_inputs(w);
    InitialHeading heading;
    const Setup su = start_run(w, c, start, heading);
    const double threshold = fusion::chi_square_quantile<double>(1, 1.0 - config.gnss.time_offset_p_value);
    // The velocity's lag against the IMU, from a pass at offset 0 that fuses the positions only:
    // a pass fed the late velocities bends its attitude and biases toward them, and the inertial
    // velocity it integrates then lags with them (by 0.02-0.03 s of 0.15 s on a simulated drive).
    VelocityLagEstimate v;
    if (config.gnss.use_velocity) {
      imunav::Config positions_only = c;
      positions_only.gnss.use_velocity = false;
      Search probe(w, positions_only, su, start, heading);
      std::vector<InertialVelocity> inertial;
      std::vector<GnssVelocityFix> velocities;
      inertial.reserve(w.imu.size());
      probe.evaluate(0.0, &inertial, &velocities);
      v = estimate_velocity_lag(inertial, velocities, lo, hi, threshold);
    }
    // The position offset: with the velocity held at its lag when that is significant, else with
    // the velocity moving with the position.
    Search s(w, c, su, start, heading, v.status == "significant" ? v.value_s : NAN);
    search(s, lo, hi);
    decide(s, config, hi, e);
    e.passes += config.gnss.use_velocity ? 1 : 0;  // the probe
    decide_velocity_lag(v, e);
    e.window_s = w.imu.back().t - w.imu.front().t;
  } catch (const std::exception& ex) {
    e = GnssLatencyEstimate{};
    e.status = "not_applied";
    e.reason = std::string("the estimation could not run on the window: ") + ex.what();
  }
  e.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return e;
}

}  // namespace imunav::engine
