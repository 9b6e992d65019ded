// imunav evaluate: errors of a trajectory against a reference; imunav config: the defaults.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/error.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"

namespace imunav::cli {
namespace {

int run_evaluate(const std::string& traj, const std::string& dataset, bool at_antenna) {
  const imunav::Dataset data = io::read_dataset(dataset);
  if (data.truth.empty()) throw std::runtime_error(dataset + ": no truth.csv to evaluate against");
  const Eigen::Vector3d point_b = at_antenna ? data.info.gnss_lever_arm_b : Eigen::Vector3d::Zero();
  const analysis::ErrorStats e = analysis::evaluate(io::read_trajectory(traj), data.truth, nullptr, nullptr, point_b);
  if (e.epochs == 0)  // never a 0.0 for nothing
    throw InputError(traj, 0, "",
                     "no epoch can be scored against " + dataset +
                         "/truth.csv: it does not overlap the trajectory in time, or the trajectory has no geodetic "
                         "position (lat, lon, alt empty)",
                     FieldKind::none);
  std::printf("%s\n", analysis::error_stats_to_json(e).dump(2).c_str());
  return 0;
}

}  // namespace

std::size_t print_errors(const std::string& name, const std::vector<imunav::TrajectoryRow>& rows,
                         const std::vector<imunav::TruthSample>& truth, const Eigen::Vector3d& lever_arm_b) {
  const analysis::ErrorStats e = analysis::evaluate(rows, truth);
  if (e.epochs == 0) return 0;
  std::printf("error against %s (%zu epochs): horizontal RMS %.3f m, 95%% %.3f m, max %.3f m, vertical RMS %.3f m\n",
              name.c_str(), e.epochs, e.horizontal_rms_m, e.horizontal_p95_m, e.horizontal_max_m, e.vertical_rms_m);
  // A lever arm of centimetres is most of a small error against a reference at the antenna.
  if (!lever_arm_b.isZero()) {
    const analysis::ErrorStats at = analysis::evaluate(rows, truth, nullptr, nullptr, lever_arm_b);
    std::printf("  with the trajectory moved to the GNSS antenna (lever arm %.3f m; where a receiver's RTK reference "
                "is): horizontal RMS %.3f m, 95%% %.3f m, max %.3f m, vertical RMS %.3f m\n",
                lever_arm_b.norm(), at.horizontal_rms_m, at.horizontal_p95_m, at.horizontal_max_m, at.vertical_rms_m);
  }
  return e.epochs;
}

void add_evaluate_command(CLI::App& app, Commands& out) {
  auto traj = std::make_shared<std::string>();
  auto dataset = std::make_shared<std::string>();
  auto at_antenna = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("evaluate", "errors of a trajectory.csv against a dataset's truth.csv");
  cmd->add_option("TRAJECTORY", *traj, "trajectory.csv")->required();
  cmd->add_option("DATASET_DIR", *dataset, "dataset with truth.csv")->required();
  cmd->add_flag("--at-antenna", *at_antenna,
                "compare the trajectory's positions moved from the IMU to the GNSS antenna (dataset.json "
                "gnss_lever_arm_m), where a receiver's own RTK reference is");
  out.push_back({cmd, [traj, dataset, at_antenna] { return run_evaluate(*traj, *dataset, *at_antenna); }});
}

void add_config_command(CLI::App& app, Commands& out) {
  auto reference = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("config", "print the default configuration (every key) or its reference");
  cmd->add_flag("--reference", *reference, "print the key reference (the configs/README.md table) instead");
  out.push_back({cmd, [reference] {
                   std::printf("%s\n", *reference ? io::config_reference_markdown().c_str()
                                                  : io::config_to_json(io::default_config()).dump(2).c_str());
                   return 0;
                 }});
}

}  // namespace imunav::cli
