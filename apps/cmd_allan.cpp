// imunav allan: overlapping Allan deviation of a static recording and the noise figures read off it
// (tuning/allan_analysis.hpp): allan.json (an imu preset), allan_report.json, allan_gyro.svg, allan_accel.svg.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <vector>

#include "commands.hpp"
#include "log_input.hpp"
#include "imunav/analysis/allan_analysis.hpp"
#include "imunav/base/files.hpp"

namespace imunav::cli {
namespace {

struct AllanArgs {
  std::string input, out, name;
  int per_decade = 10;
  bool quiet = false;
  double from_s = 0, to_s = INFINITY;  // window, seconds after the first IMU sample
};

void write_text(const std::filesystem::path& p, const std::string& text) { imunav::write_file_atomic(p.string(), text); }

void print_row(const char* what, const std::array<analysis::AllanAxisFigures, 3>& ax, double analysis::AllanAxisFigures::*f,
               const char* unit) {
  std::printf("  %-22s", what);
  for (const auto& a : ax) {
    const double v = a.*f;
    if (std::isfinite(v)) std::printf(" %12.4g", v);
    else std::printf(" %12s", "-");
  }
  std::printf("  %s\n", unit);
}

// Keeps the IMU samples in [from, to] seconds after the first one.
void keep_window(imunav::Dataset& d, double from_s, double to_s) {
  if (d.imu.empty() || (from_s <= 0 && to_s == INFINITY)) return;
  const double t0 = d.imu.front().t;
  std::vector<imunav::ImuSample> kept;
  for (const auto& s : d.imu)
    if (s.t - t0 >= from_s && s.t - t0 <= to_s) kept.push_back(s);
  if (kept.size() < 2)
    throw std::invalid_argument("--from " + std::to_string(from_s) + " --to " + std::to_string(to_s) +
                                ": fewer than two IMU samples in the window");
  d.imu = std::move(kept);
}

// A static recording has a constant |f|; says where it departs by more than 1 m/s^2 from its median.
void warn_if_moved(const imunav::Dataset& d) {
  std::vector<double> n;
  n.reserve(d.imu.size());
  for (const auto& s : d.imu) n.push_back(s.f_s.norm());
  std::vector<double> sorted = n;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (std::size_t i = 0; i < n.size(); ++i)
    if (std::abs(n[i] - median) > 1.0) {
      std::fprintf(stderr,
                   "warning: not static: |f| = %.2f m/s^2 against a median of %.2f at %.2f s after the start; the "
                   "figures include that motion (select the still part with --from/--to)\n",
                   n[i], median, d.imu[i].t - d.imu.front().t);
      return;
    }
}

int run_allan(const AllanArgs& a) {
  imunav::Dataset d = read_dataset_or_log(a.input, a.quiet);
  keep_window(d, a.from_s, a.to_s);
  warn_if_moved(d);
  analysis::AllanOptions opt;
  opt.per_decade = a.per_decade;
  const analysis::AllanAnalysis an = analysis::analyse_allan(d.imu, opt);
  namespace fs = std::filesystem;
  fs::create_directories(a.out);
  const std::string name = a.name.empty() ? fs::path(a.input).filename().string() : a.name;
  write_text(fs::path(a.out) / "allan.json", analysis::allan_preset_json(an, name, a.input).dump(2) + "\n");
  write_text(fs::path(a.out) / "allan_report.json", analysis::allan_report_json(an).dump(2) + "\n");
  write_text(fs::path(a.out) / "allan_gyro.svg", analysis::allan_svg(an, true, "Gyroscope Allan deviation: " + name));
  write_text(fs::path(a.out) / "allan_accel.svg", analysis::allan_svg(an, false, "Accelerometer Allan deviation: " + name));
  std::printf("%s: %zu samples at %.6g Hz, %.1f s, %zu gap(s)\n", a.input.c_str(), an.samples, an.rate_hz, an.duration_s,
              an.gaps);
  std::printf("  %-22s %12s %12s %12s\n", "", "x", "y", "z");
  using F = analysis::AllanAxisFigures;
  print_row("gyro_noise_density", an.gyro, &F::noise_density, "rad/s/sqrt(Hz)");
  print_row("gyro_bias_instability", an.gyro, &F::bias_instability, "rad/s (ADEV minimum)");
  print_row("  (IEEE B = min/0.664)", an.gyro, &F::bias_instability_coefficient, "rad/s");
  print_row("  (at tau)", an.gyro, &F::tau_at_minimum_s, "s");
  print_row("gyro_bias_random_walk", an.gyro, &F::bias_random_walk, "rad/s^2/sqrt(Hz)");
  print_row("  (upper bound)", an.gyro, &F::bias_random_walk_upper_bound, "rad/s^2/sqrt(Hz), when not observable");
  print_row("accel_noise_density", an.accel, &F::noise_density, "m/s^2/sqrt(Hz)");
  print_row("accel_bias_instability", an.accel, &F::bias_instability, "m/s^2 (ADEV minimum)");
  print_row("  (IEEE B = min/0.664)", an.accel, &F::bias_instability_coefficient, "m/s^2");
  print_row("  (at tau)", an.accel, &F::tau_at_minimum_s, "s");
  print_row("accel_bias_random_walk", an.accel, &F::bias_random_walk, "m/s^3/sqrt(Hz)");
  print_row("  (upper bound)", an.accel, &F::bias_random_walk_upper_bound, "m/s^3/sqrt(Hz), when not observable");
  std::printf("written: %s/{allan.json, allan_report.json, allan_gyro.svg, allan_accel.svg}\n", a.out.c_str());
  return 0;
}

}  // namespace

void add_allan_command(CLI::App& app, Commands& out) {
  auto a = std::make_shared<AllanArgs>();
  auto* cmd = app.add_subcommand("allan", "Allan deviation of a static IMU recording: noise figures (JSON) and plots (SVG)");
  cmd->add_option("INPUT", a->input, "static recording: dataset directory (imu.csv) or an IMUnav .BIN / logger CSV")
      ->required();
  cmd->add_option("--out", a->out, "output directory")->required();
  cmd->add_option("--name", a->name, "name in allan.json (default: the input's name)");
  cmd->add_option("--per-decade", a->per_decade, "averaging times per decade (default 10)")->check(CLI::Range(1, 100));
  cmd->add_flag("-q,--quiet", a->quiet, "no decode report on stderr");
  cmd->add_option("--from", a->from_s, "use the samples from this many seconds after the first one")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--to", a->to_s, "use the samples up to this many seconds after the first one")
      ->check(CLI::PositiveNumber);
  out.push_back({cmd, [a] { return run_allan(*a); }});
}

}  // namespace imunav::cli
