// Can the user trust a run? Every fuse ends with a verdict: "ok", "degraded" (usable, with the
// reasons to be careful) or "failed" (not to be trusted), judged from what the run counted.
//
// A run has failed when its state became non-finite, when most GNSS fixes were rejected (the
// solution left the receiver's track), when it had to restart from a fix again and again, or
// when its horizontal uncertainty grew past any use (kilometres). It is degraded when any aid was
// rejected more than its statistics allow, when the filter was restarted or repaired, when GNSS
// covered only part of the recording (or none of it: dead reckoning only), or when the
// horizontal uncertainty reached a size that makes the position a rough guess, or when the
// magnetometer judge (mag_judge.hpp) de-weighted or disabled the magnetometer.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/engine/fuse.hpp"

namespace imunav::engine {

// What the verdict is judged from beyond the summary's counts: the output as written.
struct RunHealth {
  double t_begin = 0, t_end = 0;     // the IMU time span of the run (s)
  double max_sigma_h_m = 0;          // the largest horizontal 1-sigma of the output epochs (m)
  std::size_t nonfinite_cells = 0;   // output epochs whose state or sigma was not finite
};

Verdict judge_run(const FuseSummary& s, const RunHealth& h);

// Share of the span [t_begin, t_end] within reach of a fused GNSS position update (each covers
// up to 1.5 of the median interval between fixes on either side; at most 2 s).
double gnss_coverage(const FuseSummary& s, double t_begin, double t_end);

}  // namespace imunav::engine
