// imunav simulate: a scenario file to a complete dataset directory with truth.csv.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "imunav/io/dataset_writer.hpp"
#include "imunav/io/output_dir.hpp"
#include "imunav/sim/scenario.hpp"
#include "imunav/sim/simulate.hpp"

namespace imunav::cli {
namespace {

struct SimulateArgs {
  std::string scenario, out;
  std::vector<std::string> sensor_dirs;
  long long seed = -1;
  bool quiet = false;
  bool force = false;
};

int run_simulate(const SimulateArgs& a) {
  const auto wall = std::chrono::steady_clock::now();
  const sim::Scenario sc = sim::load_scenario(a.scenario, sim::PresetDirs{a.sensor_dirs});
  const std::uint64_t seed = a.seed >= 0 ? static_cast<std::uint64_t>(a.seed) : sc.seed;
  sim::SimulationReport r;
  const io::OutputDir out_dir(a.out, io::OutputKind::dataset, a.force);  // removed again if nothing is written
  io::write_dataset(sim::simulate(sc, seed, &r), a.out);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
  std::printf("dataset: %s (%s, %.1f s, seed %llu)\n", a.out.c_str(), sc.name.c_str(), r.duration_s,
              static_cast<unsigned long long>(seed));
  if (!a.quiet) {
    std::fprintf(stderr, "  imu    %zu samples at %g Hz (%s)", r.imu_samples, sc.imu.rate_hz, sc.imu.name.c_str());
    if (r.imu_dropped) std::fprintf(stderr, ", %zu missing", r.imu_dropped);
    std::fprintf(stderr, "\n");
    if (sc.mag) std::fprintf(stderr, "  mag    %zu samples at %g Hz (%s)\n", r.mag_samples, sc.mag->rate_hz, sc.mag->name.c_str());
    if (sc.gnss)
      std::fprintf(stderr, "  gnss   %zu fixes at %g Hz (%s), %zu slots in outages, %zu outliers\n", r.gnss_fixes,
                   sc.gnss->rate_hz, sc.gnss->name.c_str(), r.gnss_outage_slots, r.gnss_outlier_t.size());
    std::fprintf(stderr, "  truth  %zu samples at %g Hz\n", r.truth_samples, sc.truth_rate_hz);
    std::fprintf(stderr, "  gyro turn-on bias [%.3g %.3g %.3g] rad/s, accel [%.3g %.3g %.3g] m/s^2 (sensor axes)\n",
                 r.gyro_turn_on_bias.x(), r.gyro_turn_on_bias.y(), r.gyro_turn_on_bias.z(), r.accel_turn_on_bias.x(),
                 r.accel_turn_on_bias.y(), r.accel_turn_on_bias.z());
    std::fprintf(stderr, "  written in %.2f s\n", secs);
  }
  return 0;
}

}  // namespace

void add_simulate_command(CLI::App& app, Commands& out) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand(
      "simulate", "simulate a scenario (configs/scenarios/README.md) into a dataset directory with truth.csv");
  cmd->add_option("--scenario", args->scenario, "scenario JSON file (configs/scenarios/*.json)")->required();
  cmd->add_option("--out", args->out, "output dataset directory (created if needed)")->required();
  cmd->add_option("--seed", args->seed, "random seed (default: the scenario's \"seed\", else 1); the same seed gives "
                                        "byte-identical files")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--sensors", args->sensor_dirs,
                  "extra folder(s) where sensor preset names are looked up first (then the scenario's folder, "
                  "../sensors next to it, and configs/sensors)");
  cmd->add_flag("--force", args->force, "write into a folder that already holds a dataset or other files (its dataset files are replaced)");
  cmd->add_flag("-q,--quiet", args->quiet, "only the one-line result on stdout");
  out.push_back({cmd, [args] { return run_simulate(*args); }});
}

}  // namespace imunav::cli
