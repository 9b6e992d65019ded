// Overlapping Allan deviation of a regularly sampled rate signal (IEEE Std 952-1997, Annex C;
// IEEE Std 1554-2005); the Allan variances of the noise terms are in sim/allan_variance.hpp.
//
// For samples y_k (rate: rad/s or m/s^2) at fs, tau0 = 1/fs, cluster size m, tau = m tau0,
// the integral theta_k = tau0 * sum_{i<k} y_i and
//   AVAR(tau) = 1 / (2 tau^2 (N - 2m)) * sum_{k=0}^{N-2m-1} (theta_{k+2m} - 2 theta_{k+m} + theta_k)^2.
#pragma once

#include <cstddef>
#include <vector>

namespace imunav::analysis {

struct AllanPoint {
  double tau_s = 0;
  double adev = 0;        // Allan deviation, units of the samples
  std::size_t terms = 0;  // N - 2m (number of overlapping differences)
};

// Cluster sizes m = 1 .. max_m, about `per_decade` per decade (rounded, unique), max_m <= (n - 1) / 2.
std::vector<std::size_t> allan_cluster_sizes(std::size_t n, int per_decade = 10, std::size_t max_m = 0);

// Overlapping Allan deviation at the given cluster sizes (those with N - 2m < 1 are left out).
std::vector<AllanPoint> overlapping_allan_deviation(const std::vector<double>& y, double rate_hz,
                                                    const std::vector<std::size_t>& cluster_sizes);
// At one averaging time: the cluster size nearest to tau * rate_hz (at least 1).
AllanPoint overlapping_allan_deviation(const std::vector<double>& y, double rate_hz, double tau_s);

}  // namespace imunav::analysis
