#include "imunav/engine/gnss_outages.hpp"

#include <algorithm>
#include <cmath>

namespace imunav::engine {

ThinnedGnss thin_gnss(const std::vector<imunav::GnssSample>& gnss, double rate_hz, double gap_s, double period_s,
                      double first_gap_after_s) {
  ThinnedGnss out;
  if (gnss.empty()) return out;
  const double t_first = gnss.front().t, t_last = gnss.back().t;
  if (gap_s > 0 && period_s > 0)
    for (double t = t_first + first_gap_after_s; t < t_last; t += period_s) out.gaps.push_back({t, t + gap_s});
  const double step = rate_hz > 0 ? 1.0 / rate_hz : 0.0;
  long last_slot = -1;
  for (const auto& g : gnss) {
    if (step > 0) {
      const long slot = static_cast<long>(std::floor((g.t - t_first) / step + 1e-6));
      if (slot == last_slot) continue;
      last_slot = slot;
    }
    const bool in_gap = std::any_of(out.gaps.begin(), out.gaps.end(), [&](const TimeWindow& w) { return w.contains(g.t); });
    if (!in_gap) out.gnss.push_back(g);
  }
  return out;
}

bool interpolate_gnss(const std::vector<imunav::GnssSample>& gnss, double t, double& lat_deg, double& lon_deg,
                      double& alt_m) {
  const auto it = std::upper_bound(gnss.begin(), gnss.end(), t, [](double v, const imunav::GnssSample& g) { return v < g.t; });
  if (it == gnss.begin() || it == gnss.end()) return false;
  const imunav::GnssSample& a = *(it - 1);
  const imunav::GnssSample& b = *it;
  const double u = (t - a.t) / (b.t - a.t);
  lat_deg = a.lat_deg + u * (b.lat_deg - a.lat_deg);
  lon_deg = a.lon_deg + u * (b.lon_deg - a.lon_deg);
  alt_m = a.alt_m + u * (b.alt_m - a.alt_m);
  return true;
}

}  // namespace imunav::engine
