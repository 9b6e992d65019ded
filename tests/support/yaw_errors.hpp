// The yaw errors of a run against its truth (analysis::evaluate's per-epoch errors): RMS and
// largest, over the epochs from a time on (a start-up transient left out).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "imunav/analysis/evaluate.hpp"

namespace imunav::test {

struct YawErrors {
  double rms_deg = NAN, max_deg = 0;
  std::size_t epochs = 0;
};

inline YawErrors yaw_errors(const std::vector<analysis::EpochError>& per_epoch, double from_t = -INFINITY) {
  YawErrors y;
  double s2 = 0;
  for (const analysis::EpochError& e : per_epoch) {
    if (e.t < from_t) continue;
    s2 += e.yaw_deg * e.yaw_deg;
    y.max_deg = std::max(y.max_deg, std::abs(e.yaw_deg));
    ++y.epochs;
  }
  if (y.epochs > 0) y.rms_deg = std::sqrt(s2 / static_cast<double>(y.epochs));
  return y;
}

}  // namespace imunav::test
