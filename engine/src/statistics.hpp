// Medians the engine's estimates share (engine internal): the mean of the two middle values for
// the magnetometer judge's robust statistics, the upper middle one (the nth_element at n / 2) for
// typical intervals and residual sizes. NaN for none.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

namespace imunav::engine {

inline double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
  if (v.size() % 2) return v[h];
  return 0.5 * (v[h] + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h)));
}

inline double upper_median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The upper median of the intervals between consecutive values of t (sorted): NaN for fewer than two.
template <class T, class Time>
double median_interval(const std::vector<T>& v, Time time) {
  std::vector<double> d;
  for (std::size_t i = 1; i < v.size(); ++i) d.push_back(time(v[i]) - time(v[i - 1]));
  return upper_median(std::move(d));
}

}  // namespace imunav::engine
