#include "gnss_latency.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <string>
#include <vector>

#include "imunav/fusion/chi_square.hpp"
#include "pass.hpp"
#include "run_start.hpp"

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

class Search {
 public:
  Search(imunav::Dataset& window, const imunav::Config& config, const Setup& su, const FuseSummary& start,
         const InitialHeading& heading)
      : w_(window), config_(config), su_(su), start_(start), heading_(heading) {
    for (const auto& g : w_.gnss) t_stamp_.push_back(g.t);
  }

  // Runs a forward pass with the fixes moved by tau; returns its index in candidates().
  std::size_t evaluate(double tau) {
    for (std::size_t i = 0; i < w_.gnss.size(); ++i) w_.gnss[i].t = t_stamp_[i] - tau;
    std::vector<GnssScore> rec;
    rec.reserve(2 * w_.gnss.size());
    FuseSummary scratch = start_;
    Pass pass(w_, config_, su_, scratch);
    pass.score_gnss_into(&rec);
    pass.run(heading_, nullptr, nullptr, false);
    Candidate c;
    c.tau = tau;
    c.score.assign(2 * w_.gnss.size(), NAN);
    c.gated.assign(2 * w_.gnss.size(), 0);
    for (const GnssScore& s : rec) {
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
    for (std::size_t key = 0; key < 2 * t_stamp_.size(); ++key) {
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
    for (std::size_t key = 0; key < 2 * t_stamp_.size(); ++key) {
      bool common = true;
      for (const Candidate& c : cand_) common = common && std::isfinite(c.score[key]);
      if (common && cand_[i].gated[key]) ++n;
    }
    return n;
  }

  const std::vector<Candidate>& candidates() const { return cand_; }

 private:
  imunav::Dataset& w_;
  const imunav::Config& config_;
  const Setup& su_;
  const FuseSummary& start_;
  const InitialHeading& heading_;
  std::vector<double> t_stamp_;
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
  for (int i = 0; i <= 4; ++i) s.evaluate(i == 0 ? lo : (i - 1) * hi / 3.0);  // lo, 0, max/3, 2max/3, max
  for (int r = 0; r < kRefinements; ++r) {
    const Parabola p = fit(s.candidates(), s.nll());
    if (!p.interior) return;
    const double next = std::clamp(p.vertex, lo, hi);
    double nearest = INFINITY;
    for (const Candidate& c : s.candidates()) nearest = std::min(nearest, std::abs(c.tau - next));
    if (nearest < kResolution_s) return;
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
    Search s(w, c, su, start, heading);
    search(s, lo, hi);
    decide(s, config, hi, e);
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
