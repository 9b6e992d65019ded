// The report's first section, "Can I trust this run?" (analysis internal): the verdict with its
// reasons, the accuracy against the reference, the accuracy in each GNSS gap, the horizontal
// error (or, without a reference, the horizontal sigma) against time with the gaps, gated updates
// and divergence resets on it, and the warnings.
#pragma once

#include "report_page.hpp"

#include <imunav/base/dataset.hpp>
#include <imunav/base/trajectory_row.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace imunav::analysis::detail {

// What the run's innovations.csv and events.csv say about time (absolute t, in time order).
struct RunTimes {
  std::vector<double> gnss_fused;  // fused GNSS position updates
  std::vector<double> gated;       // gated updates of any sensor
  std::vector<double> resets;      // divergence resets
  bool have_innovations = false;
};

// False when summary.json says the run had no geodetic reference ("reference": {"source": "none"}):
// its lat / lon / alt are empty and nothing geodetic (fixes, truth) can be drawn or scored with it.
bool geodetic_reference(const nlohmann::json& summary);

// Reads run_dir/innovations.csv and run_dir/events.csv where they exist; without
// innovations.csv the GNSS times are those of `data`'s fixes (if any).
RunTimes read_run_times(const std::string& run_dir, const Dataset* data);

// `data`: the input dataset when it was found (its truth.csv is the reference); t0 and x_label:
// the time axis of the page's plots.
void trust_section(Page& page, const nlohmann::json& summary, const std::vector<TrajectoryRow>& rows,
                   const Dataset* data, const RunTimes& times, double t0, const std::string& x_label);

}  // namespace imunav::analysis::detail
