// tune(): the driver of the noise tuning (tune.hpp): the start and bounds of every parameter,
// the headings frozen per round, one Ceres optimisation per round (Levenberg-Marquardt with
// truth, L-BFGS without), the result never worse than the start, and the errors against truth
// before and after.
#include "imunav/tuning/tune.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include "imunav/engine/fuse.hpp"
#include "likelihood.hpp"
#include "parallel.hpp"
#include "parameters.hpp"
#include "problem.hpp"
#include "truth_cost.hpp"

namespace imunav::tuning {

using namespace detail;

namespace {

// How much worse than the start (or round 1) a result may be, run as configured, and still be
// handed out: a factor on the horizontal RMS (truth), or a negative log-likelihood per fused
// update (truth-free; it can be negative, so not a factor).
constexpr double kAsUsedMargin = 1.1;
constexpr double kAsUsedNllPerUpdate = 0.1;

// The initial heading each dataset gets with configuration c, frozen into it (heading_source
// fixed): the GNSS in-motion alignment is a discrete decision (which fix completes it) that
// depends on the noises, and would make the cost jump; so are the estimated vehicle mounting and
// the magnetometer judge's verdict. Returns the headings (NaN: never known).
std::vector<double> freeze_headings(const std::vector<imunav::Dataset>& data, const imunav::Config& c, int threads,
                                    bool estimate_delays, bool detect_platform, std::vector<imunav::Config>& out) {
  out.assign(data.size(), c);
  std::vector<double> yaw(data.size(), NAN);
  parallel_for(data.size(), threads, [&](std::size_t d) {
    imunav::Config x = c;
    x.output.rate_hz = 1e-3;
    x.smoother.enabled = false;
    x.gnss.estimate_time_offset = estimate_delays;
    x.platform.detect = detect_platform;
    const engine::FuseSummary s = engine::fuse(data[d], x, [](const imunav::TrajectoryRow&) {});
    // The platform's aid as the engine will apply it: a detected vehicle is tuned with its
    // constraint (the noises of a filter without it are not those of the filter in use: on the
    // real drive they made the forward error 7 % worse on the data they were tuned on). A
    // detected walker is tuned without its step update, which a detected walker fuses only in
    // GNSS gaps of platform.walking_gnss_gap_s and a configured one always.
    if (s.platform.source == "detected" && s.platform.mode == "vehicle") out[d].vehicle.enabled = true;
    // The receiver's delays, estimated here when the base estimates them, are held at what this
    // run found: the noises are tuned on fixes at the times the engine will use.
    out[d].gnss.time_offset_s = s.gnss_time_offset_s;
    out[d].gnss.velocity_lag_s = s.gnss_time_offset_estimate.velocity_lag_s;
    // The magnetometer judge's verdict is as discrete (and its reference pass costs twice a run:
    // 0.11 s against 0.04 s for the simulated phone drive): one it switches off stays off, one it
    // uses stays used, with the hard iron it fitted held as a known bias (mag.bias_ut). A
    // de-weighted one is judged again in each run (its scale multiplies the tuned mag.noise_ut).
    if (s.mag_judge.status == "disabled") out[d].mag.enabled = false;
    if (s.mag_judge.status == "used" && !s.mag_judge.bias_fitted) out[d].mag.judge = false;
    if (s.mag_judge.status == "used" && s.mag_judge.bias_fitted && !x.mag.bias_known() &&
        (s.mag_judge.bias_sigma_ut.array() > 0).all()) {
      out[d].mag.judge = false;
      out[d].mag.bias_ut = s.mag_judge.bias_ut;
      out[d].mag.bias_sigma_ut = s.mag_judge.bias_sigma_ut;
    }
    // So is the GNSS correlation estimate (its test compares the fix-to-fix changes with the
    // reported accuracies times the tuned gnss.position_noise_scale, and its forward pass over ten
    // minutes would double every run): its factor is kept apart from the tuned scale.
    if (s.gnss_correlation_estimate.status == "applied")
      out[d].gnss.correlation_noise_scale = s.gnss_correlation_estimate.noise_scale;
    out[d].gnss.estimate_correlation = false;
    if (!s.alignment.heading_known) return;
    // A configured vehicle's mounting (estimated from the reference pass) is as discrete.
    const engine::PlatformDecision& p = s.platform;
    if (p.mount_estimated) {
      out[d].vehicle.mount_rpy_deg = p.mount_rpy_deg;
      out[d].vehicle.estimate_mount = false;
    }
    yaw[d] = std::remainder(s.alignment.yaw_deg, 360.0);
    out[d].init.heading_source = "fixed";
    out[d].init.heading_deg = yaw[d];
    out[d].init.sigma_yaw_deg = std::max(s.alignment.heading_sigma_deg, 0.1);
  });
  return yaw;
}

// What the engine decides by itself on a recording (estimates and verdicts the tuner holds fixed
// while it tunes: freeze_headings), read off a run as configured. NaN: not estimated in that run
// (switched off, or given by the configuration, e.g. a tuned gnss.time_offset_s).
struct Decisions {
  double time_offset_s = NAN, velocity_lag_s = NAN, correlation_scale = NAN;
  std::string mag, platform;
};
Decisions decisions_of(const engine::FuseSummary& s) {
  Decisions d;
  const std::string& lat = s.gnss_time_offset_estimate.status;
  if (lat == "applied" || lat == "not_applied") {
    d.time_offset_s = s.gnss_time_offset_s;
    d.velocity_lag_s = s.gnss_time_offset_estimate.velocity_lag_s;
  }
  const std::string& cor = s.gnss_correlation_estimate.status;
  if (cor == "applied" || cor == "not_applied")
    d.correlation_scale = cor == "applied" ? s.gnss_correlation_estimate.noise_scale : 1.0;
  d.mag = s.mag_judge.status;
  d.platform = s.platform.mode;
  return d;
}
// What changed from a to b that the tuned noises were not tuned with ("" when nothing did):
// a latency or velocity lag moved by more than 20 ms (0.6 m at 30 m/s), the correlation factor by
// more than 1.5x (each compared where both runs estimated it), the magnetometer verdict or the
// platform's aid.
std::string decision_change(const Decisions& a, const Decisions& b) {
  char w[200];
  std::string out;
  auto add = [&](const char* what) { out += (out.empty() ? "" : "; ") + std::string(what); };
  if (std::abs(a.time_offset_s - b.time_offset_s) > 0.02) {  // false when either is NaN
    std::snprintf(w, sizeof w, "the GNSS latency %.3f -> %.3f s", a.time_offset_s, b.time_offset_s);
    add(w);
  }
  if (std::abs(a.velocity_lag_s - b.velocity_lag_s) > 0.02) {
    std::snprintf(w, sizeof w, "the GNSS velocity lag %.3f -> %.3f s", a.velocity_lag_s, b.velocity_lag_s);
    add(w);
  }
  if (std::abs(std::log(a.correlation_scale / b.correlation_scale)) > std::log(1.5)) {
    std::snprintf(w, sizeof w, "the GNSS correlation factor %.3g -> %.3g", a.correlation_scale, b.correlation_scale);
    add(w);
  }
  if (a.mag != b.mag) add(("the magnetometer " + a.mag + " -> " + b.mag).c_str());
  if (a.platform != b.platform) add(("the aid " + a.platform + " -> " + b.platform).c_str());
  return out;
}

// The configuration the cost runs with: GNSS and magnetometer gates off (the aids keep theirs:
// tuning_config()), and the output of the objective (truth-free the NLL switches the smoother
// off itself).
imunav::Config inner_config(const imunav::Config& c, const TuneOptions& opt) {
  imunav::Config t = tuning_config(c);
  t.smoother.enabled = opt.objective == Objective::smoothed && !opt.truth_free;
  t.second_thread = false;  // the runs are already spread over the threads
  return t;
}

// Physically plausible bounds (TuneOptions::plausible_bounds), truth-free only: the innovations
// cannot tell a slowly wandering receiver error (multipath, atmosphere: correlated over tens of
// seconds) from the vehicle's motion, so the likelihood of a phone-grade drive prefers fixes that
// are far more precise than the receiver says (a scale of 0.03 has been seen: sigmas 13-27x too
// small, the filter then follows the wander and reports centimetres). A receiver's own accuracy
// estimate is what describes that total error; it is trusted to within a factor of 2 optimistic
// to 5 pessimistic by default. A start value outside the range widens it to include the start
// (the user's configuration says otherwise). With truth the errors themselves decide: the table's
// range.
void plausible_range(const std::string& key, const TuneOptions& opt, TunedParameter& p) {
  if (!opt.truth_free || !opt.plausible_bounds) return;
  if (key != "gnss.position_noise_scale" && key != "gnss.velocity_noise_scale") return;
  p.lower = std::min(opt.plausible_scale_lower, p.start);
  p.upper = std::max(opt.plausible_scale_upper, p.start);
  p.plausible_bound = true;
}

}  // namespace

TuneResult tune(const std::vector<imunav::Dataset>& data, const imunav::Config& base_in, const TuneOptions& opt) {
  const auto wall = std::chrono::steady_clock::now();
  if (data.empty()) throw std::invalid_argument("tune: no datasets");
  if (!(opt.log_step > 0)) throw std::invalid_argument("tune: log_step must be > 0");
  if (!(opt.prior_decades >= 0)) throw std::invalid_argument("tune: prior_decades must be >= 0");
  if (!(opt.error_correlation_s > 0)) throw std::invalid_argument("tune: error_correlation_s must be > 0");
  if (opt.max_iterations < 1) throw std::invalid_argument("tune: max_iterations must be >= 1");
  if (!(opt.consistency_weight >= 0)) throw std::invalid_argument("tune: consistency_weight must be >= 0");
  if (!(opt.significance >= 0)) throw std::invalid_argument("tune: significance must be >= 0");
  if (opt.plausible_bounds && !(opt.plausible_scale_lower > 0 && opt.plausible_scale_upper > opt.plausible_scale_lower))
    throw std::invalid_argument("tune: the plausible scale range must be 0 < lower < upper");
  TuneResult res;
  res.cost_kind = opt.truth_free ? "nll" : "truth";
  res.objective = opt.objective;

  Tuner t{data, {}, {}, {}, {}, opt, {opt.position_weight, opt.velocity_weight, opt.attitude_weight}, {}, {}, 1, {}, {}, {}, {}, {}, 0.0, {}, {}, {}, {}};
  for (const std::string& p : opt.params.empty() ? default_tune_parameters(data, base_in) : opt.params) {
    const std::string key = tunable_key(p);
    if (std::find(t.keys.begin(), t.keys.end(), key) != t.keys.end())
      throw std::invalid_argument("tune: parameter " + key + " given twice");
    t.keys.push_back(key);
  }
  if (t.keys.empty()) throw std::invalid_argument("tune: nothing to tune");
  t.judged = judged_streams(t.keys);
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  t.threads = opt.threads > 0 ? opt.threads : hw;

  std::vector<double> u(t.n());
  for (std::size_t i = 0; i < t.n(); ++i) {
    const TunableInfo& inf = info(t.keys[i]);
    TunedParameter tp;
    tp.key = inf.key;
    tp.unit = inf.unit;
    tp.lower = inf.lower;
    tp.upper = inf.upper;
    tp.start = get_parameter(base_in, inf.key);
    if (!(tp.start > 0) && inf.linear_unit == 0) tp.start = std::sqrt(inf.lower * inf.upper);
    plausible_range(inf.key, opt, tp);
    const double s = std::clamp(tp.start, tp.lower, tp.upper);
    if (s != tp.start) res.warnings.push_back(inf.key + ": the start value is outside the bounds; clamped");
    u[i] = u_of_value(inf.key, s);
    // The optimiser's hard bounds are the table's; a plausible range is a soft one (Tuner::soft_lo).
    t.lo.push_back(u_of_value(inf.key, inf.lower));
    t.hi.push_back(u_of_value(inf.key, inf.upper));
    t.soft_lo.push_back(tp.plausible_bound ? u_of_value(inf.key, tp.lower) : -INFINITY);
    t.soft_hi.push_back(tp.plausible_bound ? u_of_value(inf.key, tp.upper) : INFINITY);
    res.params.push_back(tp);
  }
  t.u0 = u;
  t.sigma_u.assign(t.n(), opt.prior_decades > 0 ? opt.prior_decades * std::log(10.0) : INFINITY);
  auto values_of = [&](const std::vector<double>& uu) {
    std::vector<double> v(uu.size());
    for (std::size_t i = 0; i < uu.size(); ++i) v[i] = value_of_u(t.keys[i], uu[i]);
    return v;
  };
  auto config_of = [&](const std::vector<double>& uu) {
    imunav::Config c = base_in;
    for (std::size_t i = 0; i < t.n(); ++i) set_parameter(c, t.keys[i], value_of_u(t.keys[i], uu[i]));
    return c;
  };
  res.datasets.resize(data.size());
  for (std::size_t d = 0; d < data.size(); ++d) {
    res.datasets[d].name = data[d].info.name.empty() ? data[d].dir : data[d].info.name;
    res.datasets[d].has_truth = !data[d].truth.empty();
    if (!opt.truth_free) {
      t.layouts.push_back(truth_layout(data[d]));
      t.layouts.back().judged = t.judged;
      if (t.layouts.back().epochs.empty())
        throw std::invalid_argument("tune: " + res.datasets[d].name +
                                    " has no truth.csv epochs inside its IMU time span (use truth-free tuning)");
      res.datasets[d].updates = t.layouts.back().errors();
    }
  }
  t.data_scale.assign(data.size(), 1.0);
  t.last_u.assign(data.size(), {});
  t.last_r.assign(data.size(), {});
  t.last_ju.assign(data.size(), {});
  t.last_j.assign(data.size(), {});

  // The cost of every dataset at uu with the current frozen headings (unregularised; truth-free
  // the weighted NIS penalties of the datasets go to pen).
  std::vector<double> pen;
  auto costs = [&](const std::vector<double>& uu, std::vector<double>& per, std::vector<std::size_t>* updates) {
    pen.assign(data.size(), 0.0);
    if (opt.truth_free) {
      double total = 0;
      if (!t.nll(uu.data(), &total, nullptr, &per, updates, &pen))
        throw std::runtime_error("tune: the negative log-likelihood is not finite");
      for (double p : pen) total -= p;
      return total;
    }
    per.resize(data.size());
    double total = 0;
    for (std::size_t d = 0; d < data.size(); ++d) {
      std::vector<double> r(t.layouts[d].residuals());
      if (!t.truth(d, uu.data(), r.data(), nullptr, 1))
        throw std::runtime_error("tune: the filter output is not finite for " + res.datasets[d].name);
      const TruthLayout& L = t.layouts[d];
      double s2 = 0, c2 = 0;
      for (std::size_t k = 0; k < r.size(); ++k) (k < L.errors() ? s2 : c2) += r[k] * r[k];
      per[d] = 0.5 * s2;
      pen[d] = 0.5 * L.consistency * c2;
      total += per[d];
    }
    return total;
  };

  // One optimisation from uu (in place); returns the Ceres summary's iterations and message.
  auto optimise = [&](std::vector<double>& uu, int& iterations, std::string& message) {
    if (opt.truth_free) {
      NllFunction* f = new NllFunction(t);
      std::vector<double> z(t.n());
      for (std::size_t i = 0; i < t.n(); ++i) z[i] = f->z_of(i, uu[i]);
      ceres::GradientProblem problem(f);  // takes ownership
      ceres::GradientProblemSolver::Options o;
      o.line_search_direction_type = ceres::LBFGS;
      o.max_num_iterations = opt.max_iterations;
      o.function_tolerance = 1e-7;
      o.parameter_tolerance = 1e-6;
      o.logging_type = ceres::SILENT;
      o.update_state_every_iteration = true;
      Progress cb(opt, [&] {
        std::vector<double> v(t.n());
        for (std::size_t i = 0; i < t.n(); ++i) v[i] = value_of_u(t.keys[i], f->u_of(i, z[i]));
        return v;
      });
      o.callbacks.push_back(&cb);
      ceres::GradientProblemSolver::Summary summary;
      ceres::Solve(o, problem, z.data(), &summary);
      for (std::size_t i = 0; i < t.n(); ++i) uu[i] = f->u_of(i, z[i]);
      iterations += static_cast<int>(summary.iterations.size()) - 1;
      message = summary.message;
      return;
    }
    const int outer = std::min<int>(t.threads, static_cast<int>(data.size()));
    const int inner = std::max(1, t.threads / std::max(1, outer));
    ceres::Problem problem;  // owns the cost functions
    for (std::size_t d = 0; d < data.size(); ++d) problem.AddResidualBlock(new TruthCost(t, d, inner), nullptr, uu.data());
    if (t.has_prior()) {
      const auto n = static_cast<Eigen::Index>(t.n());
      const Eigen::MatrixXd A = Eigen::Map<const Eigen::VectorXd>(t.sigma_u.data(), n).cwiseInverse().asDiagonal();
      const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(t.u0.data(), n);
      problem.AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, uu.data());  // 0.5 |A (u - u0)|^2
    }
    for (std::size_t i = 0; i < t.n(); ++i) {
      problem.SetParameterLowerBound(uu.data(), static_cast<int>(i), t.lo[i]);
      problem.SetParameterUpperBound(uu.data(), static_cast<int>(i), t.hi[i]);
    }
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_QR;
    o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    o.max_num_iterations = opt.max_iterations;
    o.num_threads = outer;
    o.function_tolerance = 1e-6;
    o.parameter_tolerance = 1e-5;
    o.gradient_tolerance = 1e-10;
    o.logging_type = ceres::SILENT;
    o.update_state_every_iteration = true;
    Progress cb(opt, [&] { return values_of(uu); });
    o.callbacks.push_back(&cb);
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem, &summary);
    iterations += static_cast<int>(summary.iterations.size()) - 1;
    message = summary.message;
  };

  // Round 1 with the headings the start values give; a second round when the tuned values move a
  // dataset's initial heading by more than half its sigma (at least 0.5 deg).
  // The delays are estimated once per dataset as the engine would (unless the base gives them or
  // gnss.time_offset_s is tuned), then held (tuning_config() switches the estimation off).
  const bool estimate_delays = base_in.gnss.estimate_time_offset && base_in.gnss.time_offset_s == 0 &&
                               base_in.gnss.velocity_lag_s == 0 &&
                               std::find(t.keys.begin(), t.keys.end(), "gnss.time_offset_s") == t.keys.end() &&
                               std::find(t.keys.begin(), t.keys.end(), "gnss.velocity_lag_s") == t.keys.end();
  std::vector<double> yaw = freeze_headings(data, inner_config(base_in, opt), t.threads, estimate_delays, base_in.platform.detect, t.bases);
  const std::vector<imunav::Config> bases_start = t.bases;  // the start values' headings and delays
  std::vector<double> per0, per1;
  std::vector<std::size_t> up0, up1;
  res.cost_before = costs(u, per0, opt.truth_free ? &up0 : nullptr);
  if (!opt.truth_free)
    for (std::size_t d = 0; d < data.size(); ++d) {
      // m_d independent errors (tune.hpp): 0.5 sum (s r)^2 = m_d / 2 at the start.
      const TruthLayout& L = t.layouts[d];
      const double span = data[d].truth[L.epochs.back()].t - data[d].truth[L.epochs.front()].t;
      const double m = std::max(1.0, span / opt.error_correlation_s);
      if (per0[d] > 0) t.data_scale[d] = std::sqrt(m / (2 * per0[d]));
      // The consistency residuals weigh like the m_d errors (tune.hpp, "Consistency").
      t.layouts[d].consistency = opt.consistency_weight * m;
    }
  if (!opt.truth_free && opt.consistency_weight > 0) costs(u, per0, nullptr);  // pen at the start
  if (opt.truth_free) {
    // The walls of a plausible range: 100 per fused update and unit of u^2 outside it. One unit
    // of ln(scale) changes an update's ln det S by at most 2 dof, so the NLL's pull can hold a
    // value only about dof / 100 (a few percent) outside; the result is then clamped into it.
    double n = 0;
    for (std::size_t x : up0) n += static_cast<double>(x);
    t.soft_k = 100.0 * std::max(1.0, n);
  }
  // The optimised objective: the (scaled) costs plus the prior and the NIS penalties of the
  // last costs() call.
  auto objective = [&](const std::vector<double>& uu, const std::vector<double>& per) {
    double o = t.prior(uu.data());
    for (std::size_t d = 0; d < per.size(); ++d) o += t.data_scale[d] * t.data_scale[d] * per[d] + pen[d];
    return o;
  };
  const double objective0 = objective(u, per0);
  double objective1 = objective0, objective_round1 = objective0;
  const std::vector<double> u0 = u;
  std::vector<double> u_first;               // round 1's result, with ...
  std::vector<imunav::Config> bases_first;  // ... the headings it was tuned with
  for (int round = 0; round < 2; ++round) {
    const std::vector<double> u_round = u;
    optimise(u, res.iterations, res.termination);
    // A plausible range is kept exactly: its soft walls leave a value a few percent outside.
    for (std::size_t i = 0; i < t.n(); ++i) u[i] = std::clamp(u[i], t.soft_lo[i], t.soft_hi[i]);
    double before_round = objective0;
    if (round > 0) {  // the headings changed: the start of this round has another cost
      std::vector<double> per_round;
      costs(u_round, per_round, nullptr);
      before_round = objective(u_round, per_round);
    }
    double after = costs(u, per1, opt.truth_free ? &up1 : nullptr);
    objective1 = objective(u, per1);
    if (objective1 > before_round) {  // never worse than where the round started
      u = u_round;
      after = costs(u, per1, opt.truth_free ? &up1 : nullptr);
      objective1 = objective(u, per1);
    }
    res.cost_after = after;
    res.rounds = round + 1;
    if (round == 0) objective_round1 = objective1;
    if (round == 1) break;
    u_first = u;
    bases_first = t.bases;
    std::vector<imunav::Config> bases;
    const std::vector<double> yaw1 =
        freeze_headings(data, inner_config(config_of(u), opt), t.threads, estimate_delays, base_in.platform.detect, bases);
    bool moved = false;
    for (std::size_t d = 0; d < data.size(); ++d) {
      const double tol = std::max(0.5, 0.5 * t.bases[d].init.sigma_yaw_deg);
      if (std::isfinite(yaw[d]) != std::isfinite(yaw1[d]) ||
          (std::isfinite(yaw[d]) && std::abs(std::remainder(yaw1[d] - yaw[d], 360.0)) > tol))
        moved = true;
    }
    if (!moved) break;
    res.warnings.push_back("the tuned noises change the initial heading alignment: tuned again with the new headings");
    t.bases = bases;
    t.forget();
    yaw = yaw1;
  }
  res.objective_before = objective0;
  res.objective_after = res.objective_optimised = objective1;
  for (std::size_t i = 0; i < t.n(); ++i) res.params[i].optimised = value_of_u(t.keys[i], u[i]);
  // Akaike: k parameters fitted to pure noise lower -ln L by k / 2 on average, and a model is
  // worth its k parameters when it lowers -ln L by more than k. The truth objective is -ln L of
  // the m_d errors (linearised, tune.hpp), the truth-free one -2 ln L. Round 1's gain decides (a
  // second round starts from its result under other headings). On 131 s of the real drive the
  // tuned noises lowered the truth objective by about 0.1 for 5 parameters and were worse on the
  // drive's other half (tests/tuning/honest.cpp); on the simulated 10-minute drive the gain is 122.
  const double k_params = opt.significance * static_cast<double>(t.n()) * (opt.truth_free ? 2.0 : 1.0);
  const double gain = objective0 - objective_round1;
  // The start values handed out, with their own headings and delays (not round 2's).
  auto keep_start = [&] {
    u = u0;
    if (res.rounds == 2) {
      t.bases = bases_start;
      t.forget();
    }
    res.objective_after = objective0;
    res.cost_after = res.cost_before;
    per1 = per0;
    up1 = up0;
  };
  if (objective1 > objective0 && res.rounds == 1) {
    keep_start();
    res.warnings.push_back("tuning did not lower the cost; the start values are kept");
  } else if (u != u0 && gain < k_params) {
    char w[400];
    std::snprintf(w, sizeof w,
                  "tuning lowered the objective by %.3g, less than the %.3g that %zu tuned parameters must pay for "
                  "(Akaike; --significance): the data do not tell these values from the start's, which are kept "
                  "(longer or more recordings may)",
                  gain, k_params, t.n());
    res.warnings.push_back(w);
    keep_start();
  } else if (u != u0) {
    // As used, each configuration aligns its own heading. A result clearly worse than the start or
    // than round 1's on the data it was tuned on (by more than kAsUsedMargin: the horizontal RMS
    // is not the tuner's whole cost, so a slightly worse one may be a better result) is not
    // handed out; the best of them is. (A second round whose new headings sent the filter off
    // ended at 12x the start's horizontal error on a simulated drive.)
    std::vector<std::vector<double>> cand = {u0, u};
    if (res.rounds == 2 && u_first != u && u_first != u0) cand.push_back(u_first);
    std::vector<double> v(cand.size() * data.size());
    std::vector<std::size_t> n(v.size(), 0);
    std::vector<Decisions> dec(v.size());
    parallel_for(v.size(), t.threads, [&](std::size_t i) {
      imunav::Config c = config_of(cand[i / data.size()]);
      c.smoother.enabled = opt.objective == Objective::smoothed;
      const imunav::Dataset& d = data[i % data.size()];
      if (opt.truth_free) {
        // The likelihood is taken as tuned (sensor gates off, the tuner's fixed latency); what the
        // engine decides by itself comes from a run as configured.
        const NllTerms nt = nll_terms(d, c, t.judged);
        v[i] = nt.nll;
        n[i] = nt.updates;
        imunav::Config f = c;
        f.output.rate_hz = 1e-3;
        f.smoother.enabled = false;
        dec[i] = decisions_of(engine::fuse(d, f, [](const imunav::TrajectoryRow&) {}));
      } else {
        engine::FuseSummary s;
        v[i] = truth_errors(d, c, &s).horizontal_rms_m;
        dec[i] = decisions_of(s);
      }
    });
    // A candidate whose run as configured decides otherwise than what it was tuned under (the engine's own
    // estimates move with the noises: a latency the tuned noises no longer find, say) was tuned
    // for conditions it does not reproduce; truth-free nothing else would show it (a late but
    // consistent track has small innovations), and a likelihood over other streams or other
    // noises is not comparable. It is not handed out.
    // Each is compared with what it was tuned under: round 1's result and a one-round result with
    // the start's decisions; a second round's result with round 1's (its headings and delays were
    // found with round 1's noises), when round 1's is a candidate of its own.
    std::vector<std::string> change(cand.size());
    for (std::size_t k = 1; k < cand.size(); ++k)
      for (std::size_t d = 0; d < data.size(); ++d) {
        const std::size_t tuned_under = k == 1 && cand.size() == 3 ? 2 : 0;
        const std::string c = decision_change(dec[tuned_under * data.size() + d], dec[k * data.size() + d]);
        if (!c.empty()) change[k] += (change[k].empty() ? "" : "; ") + res.datasets[d].name + ": " + c;
      }
    std::vector<double> sum(cand.size(), 0.0);
    double updates = 0;
    for (std::size_t i = 0; i < v.size(); ++i) sum[i / data.size()] += v[i];
    for (std::size_t i = data.size(); i < 2 * data.size(); ++i) updates += static_cast<double>(n[i]);  // the result's
    const auto clearly_worse = [&](double x, double than) {
      return opt.truth_free ? x - than > kAsUsedNllPerUpdate * std::max(1.0, updates) : x > kAsUsedMargin * than;
    };
    std::size_t best = 1;  // the result unless it is clearly worse than another
    for (std::size_t k = 0; k < cand.size(); ++k)
      if (sum[k] < sum[best] && clearly_worse(sum[1], sum[k])) best = k;
    if (opt.truth_free && !change[1].empty()) {
      best = 0;  // the start reproduces its own decisions by construction
      for (std::size_t k = 2; k < cand.size(); ++k)
        if (change[k].empty() && sum[k] < sum[best]) best = k;
      res.warnings.push_back("run as configured, the tuned values change what the engine estimates by itself (" +
                             change[1] + "), which was held fixed while tuning: " +
                             (best == 0 ? "the start values" : "round 1's") + " are kept");
    } else if (best != 1) {
      char w[400];
      std::snprintf(w, sizeof w,
                    "run as configured (each aligning its own heading), the tuned values are worse on the tuning data "
                    "than %s (%s %.4g against %.4g): those are kept",
                    best == 0 ? "the start values" : "round 1's", opt.truth_free ? "negative log-likelihood" : "horizontal RMS sum, m",
                    sum[1], sum[best]);
      res.warnings.push_back(w);
    } else if (!change[1].empty()) {
      res.warnings.push_back("run as configured, the tuned values change what the engine estimates by itself (" +
                             change[1] + "); with truth its errors decide, and they are not worse");
    }
    if (best != 1) {
      if (best == 0) {
        keep_start();
      } else {
        u = u_first;
        t.bases = bases_first;
        t.forget();
        res.objective_after = objective_round1;
        res.cost_after = costs(u, per1, opt.truth_free ? &up1 : nullptr);
      }
    }
  }
  res.prior_cost = t.prior(u.data());
  res.prior_decades = opt.prior_decades;
  for (std::size_t d = 0; d < data.size(); ++d) {
    res.datasets[d].cost_before = per0[d];
    res.datasets[d].cost_after = per1[d];
    res.datasets[d].time_offset_s = t.bases[d].gnss.time_offset_s;
    res.datasets[d].velocity_lag_s = t.bases[d].gnss.velocity_lag_s;
    res.datasets[d].correlation_noise_scale = t.bases[d].gnss.correlation_noise_scale;
    if (opt.truth_free) {
      res.datasets[d].updates = up1[d];
      if (res.rounds == 1 && up0[d] != up1[d])
        res.warnings.push_back(res.datasets[d].name + ": the number of fused updates changed during tuning (" +
                               std::to_string(up0[d]) + " -> " + std::to_string(up1[d]) +
                               "): the likelihoods are not strictly comparable");
    }
  }

  res.config = base_in;  // with the values below
  for (std::size_t i = 0; i < t.n(); ++i) {
    TunedParameter& p = res.params[i];
    // A kept start value is handed out as given, not through exp(ln x) (1.0000000000000009e-4).
    p.value = u[i] == t.u0[i] ? std::clamp(p.start, p.lower, p.upper) : value_of_u(t.keys[i], u[i]);
    set_parameter(res.config, t.keys[i], p.value);
    const double lo = u_of_value(t.keys[i], p.lower), hi = u_of_value(t.keys[i], p.upper);
    p.at_bound = std::abs(u[i] - lo) < 0.01 * (hi - lo) || std::abs(u[i] - hi) < 0.01 * (hi - lo);
    if (!p.at_bound) continue;
    res.bounds_hit.push_back(p.key);
    char b[320];
    if (p.plausible_bound)
      std::snprintf(b, sizeof b, "%s ended at %.4g, the %s bound of its plausible range [%.3g, %.3g]: the innovations alone "
                    "would move it further (time-correlated receiver errors look precise to them); the receiver's "
                    "reported accuracy is trusted instead (TuneOptions::plausible_bounds, --wide-bounds)",
                    p.key.c_str(), p.value, u[i] - lo < hi - u[i] ? "lower" : "upper", p.lower, p.upper);
    else
      std::snprintf(b, sizeof b, "%s ended at a bound of its range (%.4g): it is not determined by these data", p.key.c_str(), p.value);
    res.warnings.push_back(b);
  }
  // The start and the tuned configuration as the objective's output: errors, sigmas, NIS.
  assess_datasets(data, base_in, res.config, opt.objective, t.threads, res.datasets);
  for (const DatasetCost& d : res.datasets)
    for (const std::string& w : consistency_warnings(d.after, d.name, t.keys)) res.warnings.push_back(w);
  {
    imunav::Config c = base_in;
    c.output.rate_hz = 1e-3;
    c.smoother.enabled = false;
    res.imu_sample_rate_hz =
        c.imu_sample_rate_hz > 0 ? c.imu_sample_rate_hz : engine::fuse(data[0], c, [](const imunav::TrajectoryRow&) {}).imu_sample_rate_hz;
  }
  res.filter_runs = t.runs.load();
  res.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  return res;
}

}  // namespace imunav::tuning
