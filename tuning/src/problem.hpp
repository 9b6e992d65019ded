// Private: the tuning problem (datasets, parameters, prior, the evaluations of the cost at a point
// u with the perturbed runs of its finite differences) and its Ceres adaptors: one residual block
// per dataset (truth mode), the first-order function of the negative log-likelihood (truth-free)
// and the progress callback.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/tuning/tune.hpp"
#include "parameters.hpp"
#include "truth_cost.hpp"

namespace imunav::tuning::detail {

struct Tuner {
  const std::vector<imunav::Dataset>& data;
  std::vector<imunav::Config> bases;  // per dataset: the tuning configuration (gates off, heading frozen)
  std::vector<std::string> keys;
  std::vector<double> lo, hi;  // bounds of u = ln(value)
  TuneOptions opt;
  Weights w;
  std::vector<TruthLayout> layouts;
  std::atomic<std::size_t> runs{0};
  int threads = 1;
  std::vector<double> u0;      // the start: centre of the prior
  std::vector<double> sigma_u; // prior standard deviation in u (infinite: no prior)
  std::vector<double> data_scale;  // truth mode, per dataset: sqrt(m_d / sum r0^2) (see tune.hpp)
  // Soft bounds in u (the plausible ranges, tune.cpp; +-inf: none): the prior is flat inside and
  // has quadratic walls soft_k (u - bound)^2 outside. Hard bounds through the tanh map would
  // stall a parameter that one long line-search step saturated: du/dz vanishes at a bound.
  std::vector<double> soft_lo, soft_hi;
  double soft_k = 0;
  // Truth mode, per dataset: the last point evaluated and its residuals, the last point whose
  // Jacobian was evaluated and that Jacobian (Tuner::truth); empty: no cache. forget() when the
  // bases change.
  std::vector<std::vector<double>> last_u, last_r, last_ju, last_j;
  StreamMask judged = kAllStreams;  // the streams whose NLL and NIS enter the cost (judged_streams)
  void forget() {
    for (auto& x : last_u) x.clear();
    for (auto& x : last_ju) x.clear();
  }

  imunav::Config config_at(const double* u, std::size_t d) const {
    imunav::Config c = bases[d];
    for (std::size_t i = 0; i < keys.size(); ++i) set_parameter(c, keys[i], value_of_u(keys[i], u[i]));
    return c;
  }
  std::size_t n() const { return keys.size(); }
  bool has_prior() const { return !sigma_u.empty() && std::isfinite(sigma_u[0]); }
  // The prior's term: truth mode 0.5 sum z^2 (Ceres' convention), truth-free sum z^2 (-2 ln p,
  // like the NLL), z = (u - u0) / sigma_u; with the gradient in u when grad is given.
  // Plus the walls of the soft bounds.
  double prior(const double* u, double* grad = nullptr) const {
    const double k = opt.truth_free ? 1.0 : 0.5;
    double c = 0;
    for (std::size_t i = 0; i < n(); ++i) {
      const double z = has_prior() ? (u[i] - u0[i]) / sigma_u[i] : 0.0;
      const double e = i < soft_lo.size() ? std::max(0.0, soft_lo[i] - u[i]) - std::max(0.0, u[i] - soft_hi[i]) : 0.0;
      c += k * z * z + soft_k * e * e;
      if (grad) grad[i] = (has_prior() ? 2 * k * z / sigma_u[i] : 0.0) - 2 * soft_k * e;
    }
    return c;
  }

  // Truth-free: the NLL plus the weighted NIS penalty of every dataset at u (total) and (with
  // grad) the central-difference gradient of their sum; all (2n + 1) x datasets runs in
  // parallel. per_dataset: the NLL alone, penalties: the weighted penalties.
  bool nll(const double* u, double* total, double* grad, std::vector<double>* per_dataset = nullptr,
           std::vector<std::size_t>* updates = nullptr, std::vector<double>* penalties = nullptr);

  // Truth: residuals of dataset d at u and (with J, row-major residuals x n) their Jacobian.
  // Truth: residuals of dataset d at u and (with J, row-major residuals x n) their Jacobian by
  // forward (or, TuneOptions::central_differences, central) differences.
  bool truth(std::size_t d, const double* u, double* r, double* J, int inner_threads);
};

// One dataset's residual block (truth mode).
class TruthCost : public ceres::CostFunction {
 public:
  TruthCost(Tuner& t, std::size_t d, int inner_threads) : t_(t), d_(d), inner_(inner_threads) {
    set_num_residuals(static_cast<int>(t.layouts[d].residuals()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(t.n()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    double* J = jacobians && jacobians[0] ? jacobians[0] : nullptr;
    try {
      if (!t_.truth(d_, params[0], residuals, J, inner_)) return false;
    } catch (const std::exception&) {
      return false;
    }
    // The errors scaled by data_scale, the consistency residuals by sqrt(their weight).
    const TruthLayout& L = t_.layouts[d_];
    const double s = t_.data_scale[d_], sc = std::sqrt(L.consistency);
    for (std::size_t k = 0; k < L.residuals(); ++k) {
      const double f = k < L.errors() ? s : sc;
      residuals[k] *= f;
      if (J)
        for (std::size_t i = 0; i < t_.n(); ++i) J[k * t_.n() + i] *= f;
    }
    return true;
  }

 private:
  Tuner& t_;
  std::size_t d_;
  int inner_;
};

// Truth-free: the NLL in z, u = c + h tanh(z / h) (see u_of).
class NllFunction : public ceres::FirstOrderFunction {
 public:
  explicit NllFunction(Tuner& t) : t_(t) {}
  int NumParameters() const override { return static_cast<int>(t_.n()); }
  bool Evaluate(const double* z, double* cost, double* gradient) const override {
    const std::size_t n = t_.n();
    std::vector<double> u(n), g(n);
    for (std::size_t i = 0; i < n; ++i) u[i] = u_of(i, z[i]);
    try {
      if (!t_.nll(u.data(), cost, gradient ? g.data() : nullptr)) return false;
    } catch (const std::exception&) {
      return false;
    }
    std::vector<double> gp(n);
    *cost += t_.prior(u.data(), gp.data());
    if (gradient)
      for (std::size_t i = 0; i < n; ++i) gradient[i] = (g[i] + gp[i]) * (1 - std::pow(std::tanh(z[i] / half(i)), 2));
    return true;
  }
  double centre(std::size_t i) const { return 0.5 * (t_.lo[i] + t_.hi[i]); }
  double half(std::size_t i) const { return 0.5 * (t_.hi[i] - t_.lo[i]); }
  // u = c + h tanh(z / h): du/dz = 1 at the centre, so a step in z is a step in ln(value) there
  // (Ceres' first line-search step is at most 1 in the steepest coordinate: a factor e).
  double u_of(std::size_t i, double z) const { return centre(i) + half(i) * std::tanh(z / half(i)); }
  double z_of(std::size_t i, double u) const {
    // Keep the start strictly inside (atanh(+-1) is infinite).
    const double s = std::clamp((u - centre(i)) / half(i), -0.999999, 0.999999);
    return half(i) * std::atanh(s);
  }

 private:
  Tuner& t_;
};

// Progress: iteration, cost, parameter values.
class Progress : public ceres::IterationCallback {
 public:
  Progress(const TuneOptions& o, std::function<std::vector<double>()> values) : o_(o), values_(std::move(values)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (o_.on_iteration) {
      TuneIteration it;
      it.iteration = s.iteration;
      it.cost = s.cost;
      it.successful = s.step_is_successful || s.iteration == 0;
      it.values = values_();
      o_.on_iteration(it);
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const TuneOptions& o_;
  std::function<std::vector<double>()> values_;
};

}  // namespace imunav::tuning::detail
