// The imunav subcommands. Each lives in its own cmd_*.cpp and registers itself here;
// imunav_main.cpp parses the command line and turns exceptions into messages and exit codes.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "imunav/base/dataset.hpp"
#include "imunav/base/trajectory_row.hpp"

namespace imunav::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;  // returns the exit code; may throw (reported as "imunav: error: ...")
};
using Commands = std::vector<Command>;

void add_fuse_command(CLI::App& app, Commands& out);
void add_stateinfo_command(CLI::App& app, Commands& out);
void add_evaluate_command(CLI::App& app, Commands& out);
void add_config_command(CLI::App& app, Commands& out);
void add_decode_command(CLI::App& app, Commands& out);
void add_simulate_command(CLI::App&, Commands&);
void add_tune_command(CLI::App& app, Commands& out);
void add_calibrate_command(CLI::App& app, Commands& out);
void add_allan_command(CLI::App& app, Commands& out);
void add_batch_command(CLI::App& app, Commands& out);
void add_report_command(CLI::App& app, Commands& out);
void add_online_command(CLI::App& app, Commands& out);
// The command line as typed (argv joined, arguments with spaces or shell characters quoted), set by
// main() before a command runs; fuse writes it into summary.json ("command_line").
// The score lines of `imunav fuse` and `online` (cmd_evaluate.cpp): "error against NAME (N epochs):
// ..." and, when the dataset has a GNSS lever arm, the same with the trajectory (the IMU's) moved
// to the antenna, where a receiver's own RTK reference is. Prints nothing and returns 0 when no
// epoch can be scored; else the epochs scored.
std::size_t print_errors(const std::string& name, const std::vector<imunav::TrajectoryRow>& rows,
                         const std::vector<imunav::TruthSample>& truth, const Eigen::Vector3d& lever_arm_b);

const std::string& command_line();
void set_command_line(int argc, const char* const* argv);

// imunav report RUN_DIR (also run by 'imunav fuse --report'); out empty: RUN_DIR/report.html.
int run_report(const std::string& run_dir, std::string out, const std::string& dataset, bool quiet);

}  // namespace imunav::cli
