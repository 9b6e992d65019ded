// imunav report: one self-contained HTML page (inline SVG plots, inline CSS, no scripts, fonts or
// other external resources) about a fused run directory (OUT_DIR of imunav fuse):
//   - "Can I trust this run?" (report_trust.hpp): the verdict, the accuracy against truth.csv, the
//     accuracy in each GNSS gap (gnss_gaps.hpp), the horizontal error (without a reference the
//     horizontal sigma) against time with the gaps shaded and gated updates and resets marked
//     (innovations.csv, events.csv), the warnings;
//   - the summary table (summary.json);
//   - the track in the local east-north plane about the run's reference, with the GNSS fixes and
//     the reference track (truth.csv) when the input dataset has them;
//   - position, velocity and attitude against time with -/+ 3 sigma bands (the sigma_* columns);
//   - the errors against truth.csv as evaluate.hpp scores them, with -/+ 3 sigma bands, and their RMS;
//   - the estimated biases and geomagnetic field (the extra columns of trajectory.csv);
//   - the normalised innovations (innovations.csv) per sensor, gated updates marked;
//   - how the run was made: summary.json's command line, imunav version and configuration.
// The input dataset is summary.json's "dataset" (tried as given, then relative to the run
// directory), or ReportOptions::dataset. When it is a device log, or missing, the errors are left
// out with a note on the page, and the track plot takes the GNSS fixes and the (decimated)
// reference from the run's trajectory.geojson. Long series are decimated (svg_plot.hpp), so the
// page size does not grow with the recording's length.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace imunav::analysis {

struct ReportOptions {
  std::string dataset;  // the input dataset directory; empty: summary.json's "dataset"
};

struct Report {
  std::string html;
  std::size_t plots = 0;           // <svg> plots on the page
  std::vector<std::string> notes;  // what was left out and why (also on the page)
};

// Builds the page. Throws InputError / std::runtime_error naming the file when trajectory.csv is
// missing or malformed; every other input is optional.
Report build_report(const std::string& run_dir, const ReportOptions& options = {});

// build_report(), written to out_path + ".tmp" and renamed to out_path.
Report write_report(const std::string& run_dir, const std::string& out_path, const ReportOptions& options = {});

}  // namespace imunav::analysis
