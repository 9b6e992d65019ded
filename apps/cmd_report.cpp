// imunav report: a fused run directory to one self-contained HTML page (io/report.hpp).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "imunav/analysis/report.hpp"

namespace imunav::cli {
namespace {

struct ReportArgs {
  std::string run_dir, out, dataset;
  bool quiet = false;
};

}  // namespace

int run_report(const std::string& run_dir, std::string out, const std::string& dataset, bool quiet) {
  if (out.empty()) out = (std::filesystem::path(run_dir) / "report.html").string();
  analysis::ReportOptions opt;
  opt.dataset = dataset;
  const analysis::Report r = analysis::write_report(run_dir, out, opt);
  std::printf("report:     %s (%zu plots, %.0f kB)\n", out.c_str(), r.plots, static_cast<double>(r.html.size()) / 1024.0);
  if (!quiet)
    for (const auto& n : r.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  return 0;
}

void add_report_command(CLI::App& app, Commands& out) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "one self-contained HTML page (inline SVG plots) about a fused run directory");
  cmd->add_option("RUN_DIR", args->run_dir, "output directory of 'imunav fuse' (trajectory.csv, summary.json, innovations.csv)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", args->out, "HTML file to write (default RUN_DIR/report.html)");
  cmd->add_option("--dataset", args->dataset,
                  "input dataset directory for the GNSS fixes and truth.csv (default: summary.json's \"dataset\")");
  cmd->add_flag("-q,--quiet", args->quiet, "no notes on stderr");
  out.push_back({cmd, [args] { return run_report(args->run_dir, args->out, args->dataset, args->quiet); }});
}

}  // namespace imunav::cli
