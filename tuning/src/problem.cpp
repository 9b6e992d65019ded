#include "problem.hpp"

#include "likelihood.hpp"
#include "parallel.hpp"

namespace imunav::tuning::detail {

bool Tuner::nll(const double* u, double* total, double* grad, std::vector<double>* per_dataset,
               std::vector<std::size_t>* updates, std::vector<double>* penalties) {
  const std::size_t D = data.size(), P = grad ? 2 * n() + 1 : 1;
  std::vector<double> v(D * P, NAN), pen(D * P, 0.0);  // v: NLL + the weighted NIS penalty
  std::vector<std::size_t> up(D * P, 0);
  parallel_for(D * P, threads, [&](std::size_t idx) {
    const std::size_t d = idx / P, p = idx % P;
    std::vector<double> x(u, u + n());
    if (p > 0) x[(p - 1) / 2] += ((p - 1) % 2 == 0 ? 1.0 : -1.0) * opt.log_step;
    ++runs;
    const NllTerms t = nll_terms(data[d], config_at(x.data(), d), judged);
    pen[idx] = opt.consistency_weight * t.nis_penalty;
    v[idx] = t.nll + pen[idx];
    up[idx] = t.updates;
  });
  *total = 0;
  for (std::size_t d = 0; d < D; ++d) *total += v[d * P];
  if (per_dataset) {
    per_dataset->resize(D);
    for (std::size_t d = 0; d < D; ++d) (*per_dataset)[d] = v[d * P] - pen[d * P];
  }
  if (penalties) {
    penalties->resize(D);
    for (std::size_t d = 0; d < D; ++d) (*penalties)[d] = pen[d * P];
  }
  if (updates) {
    updates->resize(D);
    for (std::size_t d = 0; d < D; ++d) (*updates)[d] = up[d * P];
  }
  if (!std::isfinite(*total)) return false;
  if (grad) {
    for (std::size_t i = 0; i < n(); ++i) {
      double g = 0;
      for (std::size_t d = 0; d < D; ++d) {
        const double fp = v[d * P + 1 + 2 * i], fm = v[d * P + 2 + 2 * i], f0 = v[d * P];
        if (std::isfinite(fp) && std::isfinite(fm)) g += (fp - fm) / (2 * opt.log_step);
        else if (std::isfinite(fp)) g += (fp - f0) / opt.log_step;
        else if (std::isfinite(fm)) g += (f0 - fm) / opt.log_step;
        else return false;
      }
      grad[i] = g;
    }
  }
  return true;
}

bool Tuner::truth(std::size_t d, const double* u, double* r, double* J, int inner_threads) {
  const TruthLayout& L = layouts[d];
  // Perturbed runs: +h and -h per parameter (central), or +h alone (forward differences: half the
  // runs; the Jacobian's O(h) error is a small relative change of a Gauss-Newton step).
  const bool central = opt.central_differences;
  const std::size_t m = L.residuals(), P = J ? (central ? 2 : 1) * n() + 1 : 1;
  std::vector<std::vector<double>> res(P, std::vector<double>(m));
  std::vector<char> ok(P, 0);
  // Ceres asks for the Jacobian at the point whose residuals it has just evaluated (an accepted
  // step): the centre run is then the cached one. It also asks twice in a row for the Jacobian at
  // the same point (once after the step, once at the start of the next iteration: counted on
  // rtk-drive-a, every iteration evaluated J, r, J): the second one is the cached Jacobian.
  const std::vector<double> x0(u, u + n());
  if (J && !last_ju.empty() && last_ju[d] == x0 && last_u[d] == x0) {
    std::copy(last_r[d].begin(), last_r[d].end(), r);
    std::copy(last_j[d].begin(), last_j[d].end(), J);
    return true;
  }
  const bool cached = !last_u.empty() && last_u[d] == x0;
  if (cached) {
    res[0] = last_r[d];
    ok[0] = 1;
  }
  const std::size_t first = cached ? 1 : 0;
  parallel_for(P - first, inner_threads, [&](std::size_t q) {
    const std::size_t p = q + first;
    std::vector<double> x = x0;
    if (p > 0 && central) x[(p - 1) / 2] += ((p - 1) % 2 == 0 ? 1.0 : -1.0) * opt.log_step;
    if (p > 0 && !central) x[p - 1] += opt.log_step;
    ++runs;
    ok[p] = truth_residuals(data[d], config_at(x.data(), d), L, w, res[p].data());
  });
  if (!ok[0]) return false;
  if (!last_u.empty()) {
    last_u[d] = x0;
    last_r[d] = res[0];
  }
  std::copy(res[0].begin(), res[0].end(), r);
  if (!J) return true;
  for (std::size_t i = 0; i < n(); ++i) {
    if (central) {
      const bool okp = ok[1 + 2 * i], okm = ok[2 + 2 * i];
      if (!okp && !okm) return false;
      const double h = okp && okm ? 2 * opt.log_step : opt.log_step;
      const std::vector<double>& a = okp ? res[1 + 2 * i] : res[0];
      const std::vector<double>& b = okm ? res[2 + 2 * i] : res[0];
      for (std::size_t k = 0; k < m; ++k) J[k * n() + i] = (a[k] - b[k]) / h;
      continue;
    }
    double h = opt.log_step;
    if (!ok[1 + i]) {  // the +h run failed: the backward difference
      std::vector<double> x = x0;
      x[i] -= opt.log_step;
      ++runs;
      if (!truth_residuals(data[d], config_at(x.data(), d), L, w, res[1 + i].data())) return false;
      h = -opt.log_step;
    }
    for (std::size_t k = 0; k < m; ++k) J[k * n() + i] = (res[1 + i][k] - res[0][k]) / h;
  }
  if (!last_ju.empty()) {
    last_ju[d] = x0;
    last_j[d].assign(J, J + m * n());
  }
  return true;
}

}  // namespace imunav::tuning::detail
