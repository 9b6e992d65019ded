// imunav tune: automatic noise tuning (tuning/tune.hpp) of one configuration over datasets.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "log_input.hpp"
#include "imunav/base/files.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/calibration.hpp"
#include "imunav/tuning/tune.hpp"

namespace imunav::cli {
namespace {

struct TuneArgs {
  std::vector<std::string> datasets, validate;
  std::string config_path, out, params, calibration, objective = "forward";
  bool truth_free = false, quiet = false, wide_bounds = false, central = false;
  double consistency_weight = 1.0, significance = 1.0;
  int max_iterations = 30, threads = 0;
  double log_step = 1e-2, prior_decades = 2.0;
  double position_weight = 1, velocity_weight = 1, attitude_weight = 0.1;
};

std::string leaf(const std::string& key) { return key.substr(key.find('.') + 1); }

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string errors_text(const analysis::ErrorStats& e) {
  char b[200];
  std::snprintf(b, sizeof b, "horizontal RMS %.3f m, vertical RMS %.3f m", e.horizontal_rms_m, e.vertical_rms_m);
  std::string s = b;
  if (std::isfinite(e.velocity_rms_m_s)) {
    std::snprintf(b, sizeof b, ", velocity RMS %.3f m/s", e.velocity_rms_m_s);
    s += b;
  }
  if (std::isfinite(e.attitude_rms_deg)) {
    std::snprintf(b, sizeof b, ", attitude RMS %.2f deg", e.attitude_rms_deg);
    s += b;
  }
  return s;
}

// The mean NIS per stream and (with truth) the error-to-sigma ratio of one assess() result.
std::string consistency_text(const tuning::Consistency& c) {
  std::string s;
  char b[160];
  if (std::isfinite(c.error_to_sigma)) {
    std::snprintf(b, sizeof b, "error/sigma %.2f", c.error_to_sigma);
    s = b;
  }
  for (const auto& x : c.streams) {
    std::snprintf(b, sizeof b, "%s%s NIS %.2f/%g", s.empty() ? "" : ", ", x.stream.c_str(), x.mean_nis, x.dof);
    s += b;
  }
  return s;
}

void print_datasets(const char* title, const std::vector<tuning::DatasetCost>& v, const char* objective) {
  for (const auto& d : v) {
    std::printf("  %s%s (%s):\n", title, d.name.c_str(), objective);
    if (d.has_truth)
      std::printf("    before %s\n    after  %s\n", errors_text(d.before.errors).c_str(), errors_text(d.after.errors).c_str());
    std::printf("    before %s\n    after  %s\n", consistency_text(d.before).c_str(), consistency_text(d.after).c_str());
  }
}

std::vector<imunav::Dataset> read_all(const std::vector<std::string>& paths, const std::string& calibration, bool quiet) {
  std::vector<imunav::Dataset> data;
  for (const auto& d : paths) {
    data.push_back(read_dataset_or_log(d, quiet));
    if (data.back().info.name.empty()) data.back().info.name = d;
  }
  if (!calibration.empty()) {
    const io::Calibration cal = io::load_calibration(calibration);
    for (auto& d : data) io::apply_calibration(d, cal);
  }
  return data;
}

int run_tune(const TuneArgs& a) {
  const imunav::Config base = a.config_path.empty() ? io::default_config() : io::load_config(a.config_path);
  const std::vector<imunav::Dataset> data = read_all(a.datasets, a.calibration, a.quiet);
  const std::vector<imunav::Dataset> held_out = read_all(a.validate, a.calibration, a.quiet);
  if (!a.truth_free)
    for (std::size_t i = 0; i < data.size(); ++i)
      if (data[i].truth.empty())
        throw std::invalid_argument(a.datasets[i] + " has no truth.csv: give --truth-free to tune on the innovations");

  tuning::TuneOptions opt;
  opt.params = split(a.params);
  for (auto& p : opt.params) p = tuning::tunable_key(p);  // fail early, listing the names
  opt.truth_free = a.truth_free;
  opt.objective = tuning::objective_from_string(a.objective);
  opt.plausible_bounds = !a.wide_bounds;
  opt.consistency_weight = a.consistency_weight;
  opt.significance = a.significance;
  opt.max_iterations = a.max_iterations;
  opt.threads = a.threads;
  opt.log_step = a.log_step;
  opt.central_differences = a.central;
  opt.prior_decades = a.prior_decades;
  opt.position_weight = a.position_weight;
  opt.velocity_weight = a.velocity_weight;
  opt.attitude_weight = a.attitude_weight;
  const std::vector<std::string> keys = opt.params.empty() ? tuning::default_tune_parameters(data, base) : opt.params;
  if (!a.quiet) {
    std::fprintf(stderr, "tuning %zu parameter(s) on %zu dataset(s), objective %s, cost: %s\n", keys.size(), data.size(),
                 a.objective.c_str(),
                 a.truth_free ? "negative log-likelihood of the innovations (L-BFGS)"
                              : "per-epoch errors against truth.csv (Levenberg-Marquardt)");
    std::string names;
    for (const auto& k : keys) names += " " + leaf(k);
    std::fprintf(stderr, "  parameters:%s\n", names.c_str());
    opt.on_iteration = [keys](const tuning::TuneIteration& it) {
      std::fprintf(stderr, "iter %3d  cost %-14.8g%s", it.iteration, it.cost, it.successful ? " " : "*");
      for (std::size_t i = 0; i < it.values.size() && i < keys.size(); ++i)
        std::fprintf(stderr, " %s=%.4g", leaf(keys[i]).c_str(), it.values[i]);
      std::fprintf(stderr, "\n");
    };
  }
  tuning::TuneResult r = tuning::tune(data, base, opt);
  if (!held_out.empty()) tuning::validate(r, held_out, base, a.threads);

  const nlohmann::json j = tuning::tuned_config_json(r);
  const std::filesystem::path outp(a.out);
  if (outp.has_parent_path()) std::filesystem::create_directories(outp.parent_path());
  imunav::write_file_atomic(a.out, j.dump(2) + "\n");

  std::printf("tuned configuration: %s\n", a.out.c_str());
  std::printf("cost (%s): %.8g -> %.8g after %d iteration(s), %zu filter runs, %.1f s (%s)\n", r.cost_kind.c_str(),
              r.cost_before, r.cost_after, r.iterations, r.filter_runs, r.run_time_s, r.termination.c_str());
  for (const auto& p : r.params) {
    char kept[64] = "";
    if (p.value == p.start && std::abs(std::log(p.optimised / p.start)) > 1e-3)
      std::snprintf(kept, sizeof kept, "  (optimised %.5g, not handed out)", p.optimised);
    std::printf("  %-40s %12.5g -> %-12.5g %s%s%s\n", p.key.c_str(), p.start, p.value, p.unit.c_str(),
                p.at_bound ? "  (at a bound)" : "", kept);
  }
  const nlohmann::json& id = j["tuning_report"]["identified"];
  std::printf("identified (fs = %.6g Hz): gyro_noise_density %s rad/s/sqrt(Hz), accel_noise_density %s m/s^2/sqrt(Hz),\n"
              "  gyro_bias_random_walk %s rad/s^2/sqrt(Hz), accel_bias_random_walk %s m/s^3/sqrt(Hz)\n",
              r.imu_sample_rate_hz, id["gyro_noise_density"].dump().c_str(), id["accel_noise_density"].dump().c_str(),
              id["gyro_bias_random_walk"].dump().c_str(), id["accel_bias_random_walk"].dump().c_str());
  print_datasets("", r.datasets, tuning::to_string(r.objective));
  print_datasets("validation ", r.validation, tuning::to_string(r.objective));
  for (const auto& k : r.bounds_hit) std::printf("  bound hit: %s\n", k.c_str());
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return 0;
}

}  // namespace

void add_tune_command(CLI::App& app, Commands& out) {
  auto a = std::make_shared<TuneArgs>();
  auto* cmd = app.add_subcommand("tune", "tune the filter's process and measurement noises (Ceres) over datasets");
  cmd->add_option("DATASET_DIR", a->datasets, "dataset directories (or IMUnav logs); with truth.csv unless --truth-free")
      ->required();
  cmd->add_option("--config", a->config_path, "base configuration (default: the defaults); its other keys are kept");
  cmd->add_option("--out", a->out, "tuned configuration (JSON; usable with 'imunav fuse --config')")->required();
  cmd->add_flag("--truth-free", a->truth_free,
                "no reference: minimise the negative log-likelihood of the filter's innovations");
  cmd->add_option("--objective", a->objective,
                  "forward (default: the forward filter's output) or smoothed (the RTS smoother's; several times slower): "
                  "the output the truth cost and the reported errors are of")
      ->check(CLI::IsMember({"forward", "smoothed"}));
  cmd->add_option("--validate", a->validate,
                  "held-out datasets: fused with the start and the tuned configuration, errors / sigmas / NIS reported")
      ->expected(1, -1);
  cmd->add_flag("--wide-bounds", a->wide_bounds,
                "truth-free: let the GNSS accuracy scales leave their plausible range [0.5, 5]");
  cmd->add_option("--consistency-weight", a->consistency_weight,
                  "weight of the penalties on a mean NIS outside [0.625, 1.6] x dof and, with truth, on an RMS error / RMS sigma "
                  "outside [0.87, 1.15] (default 1; 0: none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--significance", a->significance,
                  "hand out the tuned values only when the objective falls by this many units of -ln L per tuned "
                  "parameter (default 1: Akaike's criterion; 0: any gain)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--params", a->params,
                  "comma-separated parameters to tune (e.g. gyroscope_noise,accelerometer_noise,mag.noise_ut); "
                  "default: the process noises and the measurement noises the data has");
  cmd->add_option("--max-iterations", a->max_iterations, "solver iterations (default 30)")->check(CLI::PositiveNumber);
  cmd->add_option("--threads", a->threads, "parallel filter runs (default: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--log-step", a->log_step, "finite-difference step in ln(value) (default 0.01)")->check(CLI::PositiveNumber);
  cmd->add_flag("--central-differences", a->central,
                "with truth: the Jacobian from central differences (twice the runs) instead of forward ones");
  cmd->add_option("--prior-decades", a->prior_decades,
                  "standard deviation of the log-normal prior about the start values, in decades "
                  "(default 2; 0: no prior, plain least squares / maximum likelihood)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--position-weight", a->position_weight, "truth cost: residual per m of position error (default 1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--velocity-weight", a->velocity_weight, "truth cost: residual per m/s of velocity error (default 1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--attitude-weight", a->attitude_weight, "truth cost: residual per deg of attitude error (default 0.1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--calibration", a->calibration, "sensor calibration (imunav calibrate) applied to the samples first");
  cmd->add_flag("-q,--quiet", a->quiet, "no progress on stderr");
  out.push_back({cmd, [a] { return run_tune(*a); }});
}

}  // namespace imunav::cli
