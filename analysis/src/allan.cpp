#include "imunav/analysis/allan.hpp"

#include <algorithm>
#include <cmath>

namespace imunav::analysis {

std::vector<std::size_t> allan_cluster_sizes(std::size_t n, int per_decade, std::size_t max_m) {
  std::vector<std::size_t> out;
  if (n < 3) return out;
  std::size_t limit = (n - 1) / 2;
  if (max_m > 0) limit = std::min(limit, max_m);
  const double step = std::pow(10.0, 1.0 / std::max(1, per_decade));
  for (double m = 1; m <= static_cast<double>(limit) + 0.5; m *= step) {
    const auto mi = static_cast<std::size_t>(std::llround(m));
    if (mi >= 1 && mi <= limit && (out.empty() || mi > out.back())) out.push_back(mi);
  }
  return out;
}

namespace {
// theta_k = tau0 * sum of (y_i - mean) for i < k; the mean removed first keeps the sums small
// (the Allan variance does not depend on a constant).
std::vector<long double> integral(const std::vector<double>& y, double rate_hz) {
  long double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<long double>(y.size());
  std::vector<long double> theta(y.size() + 1);
  theta[0] = 0;
  const long double tau0 = 1.0L / rate_hz;
  for (std::size_t k = 0; k < y.size(); ++k) theta[k + 1] = theta[k] + (y[k] - mean) * tau0;
  return theta;
}

AllanPoint at_cluster(const std::vector<long double>& theta, double rate_hz, std::size_t m) {
  AllanPoint p;
  const std::size_t N = theta.size() - 1;
  p.tau_s = static_cast<double>(m) / rate_hz;
  if (N < 2 * m + 1) return p;
  long double sum = 0;
  // theta has N + 1 points: differences over k = 0 .. N - 2m.
  const std::size_t terms = N + 1 - 2 * m;
  for (std::size_t k = 0; k < terms; ++k) {
    const long double d = theta[k + 2 * m] - 2 * theta[k + m] + theta[k];
    sum += d * d;
  }
  const long double tau = p.tau_s;
  p.terms = terms;
  p.adev = static_cast<double>(std::sqrt(sum / (2 * tau * tau * static_cast<long double>(terms))));
  return p;
}
}  // namespace

std::vector<AllanPoint> overlapping_allan_deviation(const std::vector<double>& y, double rate_hz,
                                                    const std::vector<std::size_t>& cluster_sizes) {
  std::vector<AllanPoint> out;
  if (y.size() < 3 || !(rate_hz > 0)) return out;
  const std::vector<long double> theta = integral(y, rate_hz);
  for (std::size_t m : cluster_sizes) {
    if (m < 1 || y.size() < 2 * m + 1) continue;
    out.push_back(at_cluster(theta, rate_hz, m));
  }
  return out;
}

AllanPoint overlapping_allan_deviation(const std::vector<double>& y, double rate_hz, double tau_s) {
  const auto m = static_cast<std::size_t>(std::max(1.0, std::round(tau_s * rate_hz)));
  const std::vector<AllanPoint> p = overlapping_allan_deviation(y, rate_hz, std::vector<std::size_t>{m});
  return p.empty() ? AllanPoint{} : p.front();
}

}  // namespace imunav::analysis
