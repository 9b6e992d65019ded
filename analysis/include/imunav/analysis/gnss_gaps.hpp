// GNSS gaps (outages) of a run and how well the fusion bridged them: the intervals without a
// fused GNSS position, and the horizontal error against a reference inside each (the report's
// "accuracy per GNSS gap"; engine/gnss_outages.hpp makes such gaps on purpose).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "imunav/base/dataset.hpp"
#include "imunav/base/trajectory_row.hpp"

namespace imunav::analysis {

struct TimeWindow {
  double t0, t1;
  bool contains(double t) const { return t > t0 && t < t1; }
  double length() const { return t1 - t0; }
};

// The gaps in the GNSS position times `t` (in time order): each interval between two of them, and
// from the last one to t_end (the end of the run), longer than min_gap_s and than three median
// intervals (so that a slow receiver's normal interval is no gap). No times: no gaps.
std::vector<TimeWindow> find_gnss_gaps(const std::vector<double>& t, double t_end, double min_gap_s = 3.0);

// The horizontal error of a trajectory against the reference inside one gap.
struct GapAccuracy {
  TimeWindow gap;
  std::size_t epochs = 0;          // reference epochs inside the gap that could be scored
  double max_horizontal_m = NAN;   // largest horizontal error in the gap
  double end_horizontal_m = NAN;   // at the gap's last scored reference epoch
  double distance_m = NAN;         // horizontal distance travelled in the gap, along the reference
  double drift_percent = NAN;      // end_horizontal_m in % of distance_m (NaN below 1 m travelled)
};

// One GapAccuracy per gap (as analysis::evaluate() scores the trajectory: interpolated to the
// reference epochs; epochs without a geodetic position are not scored, nor those whose next
// trajectory row is at or after the fix that ends the gap: interpolated across that update, they
// would show the corrected position, not the drift).
std::vector<GapAccuracy> gap_accuracy(const std::vector<TrajectoryRow>& rows, const std::vector<TruthSample>& truth,
                                      const std::vector<TimeWindow>& gaps);

}  // namespace imunav::analysis
