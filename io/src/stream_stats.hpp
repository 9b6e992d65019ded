// What the device-log conversions (ULog, ROS 2 bag, phone export) tell about a decoded stream
// (io internal): a median, the IMU's gaps, and how much a magnetometer's field magnitude looks
// like the Earth's.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <imunav/base/dataset.hpp>

namespace imunav::io {

// The Earth's field magnitude lies within these anywhere at the surface (WMM: ~22.5-66.5 uT).
constexpr double kEarthFieldMin_uT = 22.0, kEarthFieldMax_uT = 67.0;

// The upper median; NAN for none.
inline double median_of(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Intervals over three times the median are gaps: counted, the largest with the time it starts
// (Conversion: any with imu_gaps, largest_imu_gap_s, largest_imu_gap_t).
template <class Conversion>
void count_imu_gaps(const std::vector<ImuSample>& imu, Conversion& c) {
  if (imu.size() < 3) return;
  std::vector<double> dt(imu.size() - 1);
  for (std::size_t i = 1; i < imu.size(); ++i) dt[i - 1] = imu[i].t - imu[i - 1].t;
  const double median = median_of(dt);
  for (std::size_t i = 0; i < dt.size(); ++i)
    if (dt[i] > 3 * median) {
      ++c.imu_gaps;
      if (dt[i] > c.largest_imu_gap_s) {
        c.largest_imu_gap_s = dt[i];
        c.largest_imu_gap_t = imu[i].t;
      }
    }
}

// A magnetometer stream's magnitude: its median, its spread (median absolute deviation over the
// median) and how far the median lies outside the Earth's range (0 inside). Of several
// instances the one with the smallest misfit, then the smallest spread, is the Earth's field.
struct FieldFit {
  double median = NAN, spread = NAN, misfit = NAN;
  bool better_than(const FieldFit& o) const { return misfit < o.misfit || (misfit == o.misfit && spread < o.spread); }
};
inline FieldFit field_fit(std::vector<double> norms) {
  FieldFit f;
  if (norms.empty()) return f;
  f.median = median_of(norms);
  for (double& n : norms) n = std::abs(n - f.median);
  f.spread = median_of(norms) / std::max(f.median, 1e-9);
  f.misfit = std::max({0.0, kEarthFieldMin_uT - f.median, f.median - kEarthFieldMax_uT});
  return f;
}

}  // namespace imunav::io
