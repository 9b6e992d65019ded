// GNSS thinning and simulated outages on a recorded dataset, and the straight-line
// interpolation baseline across them: how well does the fusion bridge a gap compared with
// joining the fixes on either side? (Finding the gaps of a run and scoring the fusion inside
// them is analysis/gnss_gaps.hpp's, whose TimeWindow the gaps here are.)
#pragma once

#include <vector>

#include "imunav/analysis/gnss_gaps.hpp"
#include "imunav/base/dataset.hpp"

namespace imunav::engine {

using analysis::TimeWindow;

struct ThinnedGnss {
  std::vector<imunav::GnssSample> gnss;
  std::vector<TimeWindow> gaps;
};

// Keeps at most one fix per 1/rate_hz seconds (the first of each period, aligned to the first
// fix), then removes every fix inside gaps of gap_s seconds that start first_gap_after_s after
// the first fix and repeat every period_s. gap_s = 0: no gaps.
ThinnedGnss thin_gnss(const std::vector<imunav::GnssSample>& gnss, double rate_hz, double gap_s, double period_s,
                      double first_gap_after_s);

// Position of the straight line between the fixes bracketing t (lat, lon, alt interpolated
// linearly in time); false when t is not between two fixes.
bool interpolate_gnss(const std::vector<imunav::GnssSample>& gnss, double t, double& lat_deg, double& lon_deg,
                      double& alt_m);

}  // namespace imunav::engine
