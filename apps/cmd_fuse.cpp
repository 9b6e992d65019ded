// imunav fuse: a dataset directory to trajectory.csv + summary.json.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>
#include <unistd.h>

#include "commands.hpp"
#include "log_input.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/exit_codes.hpp"
#include "imunav/io/output_dir.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/csv.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/calibration.hpp"

namespace imunav::cli {
namespace {

namespace fs = std::filesystem;

void print_counts(const char* name, const engine::StreamCounts& c) {
  std::fprintf(stderr, "  %-14s %6zu in, %6zu fused, %4zu gated, %4zu failed", name, c.input, c.fused, c.gated, c.failed);
  if (c.below_min_fix) std::fprintf(stderr, ", %zu below min fix", c.below_min_fix);
  if (c.outside_imu) std::fprintf(stderr, ", %zu outside IMU time", c.outside_imu);
  if (c.before_alignment) std::fprintf(stderr, ", %zu before heading alignment", c.before_alignment);
  if (c.disabled) std::fprintf(stderr, ", %zu disabled", c.disabled);
  if (c.excluded) std::fprintf(stderr, ", %zu off the model (not fused)", c.excluded);
  if (c.resets) std::fprintf(stderr, ", %zu divergence resets", c.resets);
  std::fprintf(stderr, "\n");
}

struct FuseArgs {
  std::string dataset, config_path, out, calibration, platform;
  double output_rate = -1;
  bool no_mag = false, no_gnss_velocity = false, quiet = false;
  bool smooth = false, no_smooth = false;
  bool zupt = false, vehicle = false, walking = false;
  bool scale_factors = false;
  bool report = false;
  bool force = false;
  std::vector<std::string> ros_topics;
};

int run_fuse(const FuseArgs& a) {
  const std::string& dataset = a.dataset;
  const std::string& platform = a.platform;
  const std::vector<std::string>& ros_topics = a.ros_topics;
  const bool quiet = a.quiet;
  std::string out = a.out;
  const std::string& config_path = a.config_path;
  const std::string& calibration = a.calibration;
  imunav::Config config = config_path.empty() ? io::default_config() : io::load_config(config_path);
  std::optional<io::Calibration> cal;  // imunav calibrate: applied to the samples before fusing
  if (!calibration.empty()) cal = io::load_calibration(calibration);
  if (a.smooth || a.no_smooth) config.smoother.enabled = a.smooth;
  if (a.output_rate >= 0) config.output.rate_hz = a.output_rate;
  if (a.no_mag) config.mag.enabled = false;
  if (a.no_gnss_velocity) config.gnss.use_velocity = false;
  if (a.zupt) config.zupt.enabled = true;
  if (a.vehicle) config.vehicle.enabled = true;
  if (a.walking) config.walking.enabled = true;
  if (a.scale_factors) config.imu.scale_factor_states = true;
  if (!platform.empty()) {  // overrides the configuration's choice
    config.vehicle.enabled = platform == "vehicle";
    config.walking.enabled = platform == "walking";
    config.platform.detect = platform == "auto";
  }
  if (out.empty()) out = (fs::path("imunav-out") / fs::path(dataset).lexically_normal().filename()).string();
  // A run's folder holds that run's files only; one this run created goes again if it stops before
  // writing into it (bad input).
  const io::OutputDir out_dir(out, io::OutputKind::run, a.force);
  const bool tty = isatty(fileno(stderr));
  engine::Progress progress;
  int last = -1;
  if (!quiet)
    progress = [&](double f) {
      const int pct = static_cast<int>(f * 100);
      const int shown = tty ? pct : pct / 10 * 10;  // not a terminal: a line per 10 % crossed
      if (shown == last) return;
      last = shown;
      // With the smoother the first half is the forward pass, the second the backward pass.
      const char* what = config.smoother.enabled ? (f < 0.5 ? "forward pass" : "smoothing   ") : "fusing";
      std::fprintf(stderr, tty ? "\r%s %3d %%" : "%s %3d %%\n", what, shown);
      if (tty && shown == 100) std::fprintf(stderr, "\n");
    };
  engine::FuseSummary s;
  std::vector<imunav::TruthSample> truth;  // of a dataset directory or a ULog, to score the run against
  std::string truth_name;                  // how the score names it; empty: nothing to score against
  Eigen::Vector3d lever_arm_b = Eigen::Vector3d::Zero();  // a dataset's GNSS antenna, where an RTK reference is
  const bool phone = io::is_phone_export(dataset), bag_dir = io::is_ros2_bag_dir(dataset);
  if (!ros_topics.empty() && !bag_dir && !fs::is_regular_file(dataset))
    throw std::invalid_argument("--ros-topic applies to ROS 2 bags only (" + dataset + " is a " +
                                (phone ? "Sensor Logger export folder" : "dataset directory") + ")");
  // A device log, a phone export or a bag in place of a dataset directory: decoded in memory.
  if (fs::is_regular_file(dataset) || phone || bag_dir) {
    io::InputOptions input = input_options(quiet);
    input.messages.takes = "fuse takes a dataset directory, a Sensor Logger export folder, an IMUnav .BIN / logger CSV, a "
                           "PX4 ULog or a ROS 2 bag";
    input.ros2.topics = parse_ros_topic_options(ros_topics);
    input.events.type_known = [&](const io::OpenedInput& in, const io::InputOptions&) {
      if (!ros_topics.empty() && in.type != io::LogType::ros2_bag)
        throw std::invalid_argument("--ros-topic applies to ROS 2 bags only (" + dataset + " is " + io::log_type_name(in.type) + ")");
    };
    imunav::Dataset data = io::open_input(dataset, input).dataset;
    if (cal) io::apply_calibration(data, *cal);
    s = engine::fuse_dataset_to_directory(data, dataset, config, out, progress, command_line());
    if (!data.truth.empty()) truth_name = "the log's reference";
    if (!data.truth.empty() && !data.info.truth_independent) truth_name += " (not independent: " + data.info.truth_source + ")";
    truth = std::move(data.truth);
  } else {
    imunav::Dataset data = io::read_dataset(dataset);
    // What the reader ignored or skipped (a misspelt column, ...) before the run, not after it.
    if (!quiet)
      for (const auto& w : data.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (cal) io::apply_calibration(data, *cal);
    s = engine::fuse_dataset_to_directory(data, dataset, config, out, progress, command_line());
    if (fs::exists(fs::path(dataset) / "truth.csv")) truth_name = "truth.csv";
    if (!truth_name.empty() && !data.info.truth_independent)
      truth_name += " (not independent" + (data.info.truth_source.empty() ? "" : ": " + data.info.truth_source) + ")";
    lever_arm_b = data.info.gnss_lever_arm_b;
    truth = std::move(data.truth);
  }
  const std::string traj = (fs::path(out) / "trajectory.csv").string();
  std::printf("trajectory: %s (%zu rows)\nsummary:    %s\n", traj.c_str(), s.output_rows,
              (fs::path(out) / "summary.json").string().c_str());
  if (!quiet) {
    if (engine::has_geodetic_reference(s))
      std::fprintf(stderr, "reference %.7f %.7f %.2f (%s), ", s.reference.lat_deg, s.reference.lon_deg, s.reference.alt_m,
                   s.reference_source.c_str());
    else
      std::fprintf(stderr, "reference: none (positions relative to the start), ");
    std::fprintf(stderr, "heading from %s, %zu IMU samples in %.2f s\n", s.alignment.heading_source.c_str(), s.imu.used,
                 s.run_time_s);
    std::fprintf(stderr, "platform: %s (%s): %s\n", s.platform.mode.c_str(), s.platform.source.c_str(),
                 s.platform.reason.c_str());
    if (s.platform.mount_estimated)
      std::fprintf(stderr, "  mounting estimated: roll %.1f, pitch %.1f, yaw %.1f deg (vehicle.mount_rpy_deg)\n",
                   s.platform.mount_rpy_deg.x(), s.platform.mount_rpy_deg.y(), s.platform.mount_rpy_deg.z());
    print_counts("gnss position", s.gnss_position);
    print_counts("gnss velocity", s.gnss_velocity);
    print_counts("magnetometer", s.mag);
    if (s.zupt.input) {
      print_counts("zupt", s.zupt);
      std::fprintf(stderr, "  %-14s %6zu still periods detected\n", "", s.still_periods);
    }
    if (s.zaru.input) print_counts("zaru", s.zaru);
    if (s.nhc.input) print_counts("non-holonomic", s.nhc);
    if (s.steps.input) print_counts("steps", s.steps);
    for (const auto& w : s.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  // The verdict, always (also with -q): can the result be trusted?
  std::fprintf(stderr, "verdict: %s\n", s.verdict.status.c_str());
  for (const auto& r : s.verdict.reasons) std::fprintf(stderr, "  - %s\n", r.c_str());
  if (!truth_name.empty() && !engine::has_geodetic_reference(s)) {
    std::printf("error against %s: not available (%s)\n", truth_name.c_str(), analysis::kNoGeodeticReference);
  } else if (!truth_name.empty()) {
    if (print_errors(truth_name, io::read_trajectory(traj), truth, lever_arm_b) == 0)  // never a figure for nothing
      std::printf("error against %s: not available (no reference epoch overlaps the trajectory with a geodetic "
                  "position)\n", truth_name.c_str());
  }
  if (a.report) run_report(out, "", fs::is_directory(dataset) && !phone && !bag_dir ? dataset : "", quiet);
  return s.verdict.status == "failed" ? imunav::exit_code::kRunFailed : imunav::exit_code::kOk;
}

}  // namespace

void add_fuse_command(CLI::App& app, Commands& out) {
  auto args = std::make_shared<FuseArgs>();
  auto* fuse = app.add_subcommand("fuse", "fuse a dataset directory into trajectory.csv and summary.json");
  fuse->add_option("DATASET_DIR", args->dataset,
                   "dataset directory (docs/dataset-format.md), a Sensor Logger export folder (docs/phone.md), or an "
                   "IMUnav .BIN / logger CSV, a PX4 ULog .ulg or a ROS 2 bag (directory or .db3), decoded as by 'imunav "
                   "decode --dataset'")
      ->required();
  fuse->add_option("--config", args->config_path, "JSON configuration (configs/default.json lists every key)");
  fuse->add_option("--out", args->out, "output directory (default imunav-out/<dataset name>)");
  fuse->add_option("--output-rate", args->output_rate, "output rate in Hz (0: every IMU sample)")
      ->check(CLI::NonNegativeNumber);
  fuse->add_flag("--no-mag", args->no_mag, "do not fuse the magnetometer");
  fuse->add_flag("--no-gnss-velocity", args->no_gnss_velocity, "do not fuse GNSS velocity");
  fuse->add_flag("-q,--quiet", args->quiet, "no progress or counts on stderr");
  fuse->add_flag("--smooth", args->smooth, "Rauch-Tung-Striebel smoothing over the whole recording (the default)");
  fuse->add_flag("--no-smooth", args->no_smooth, "forward filter only (what a real-time filter would output)")
      ->excludes("--smooth");
  fuse->add_flag("--zupt", args->zupt, "zero-velocity / zero-angular-rate updates while still (config zupt)");
  fuse->add_flag("--vehicle", args->vehicle,
                 "land vehicle: non-holonomic constraint while moving, ZUPT when stopped (config vehicle)");
  fuse->add_flag("--walking", args->walking,
                 "handheld walking: step detection and a per-step speed update, ZUPT when still (config walking)")
      ->excludes("--vehicle");
  fuse->add_option("--platform", args->platform,
                   "motion aid: auto (the default: detect a land vehicle or a walker and switch its aid on; config "
                   "platform), vehicle (as --vehicle), walking (as --walking), none")
      ->check(CLI::IsMember({"auto", "vehicle", "walking", "none"}))
      ->excludes("--vehicle")
      ->excludes("--walking");
  fuse->add_flag("--scale-factors", args->scale_factors,
                 "six more error states: the gyro's and the accelerometer's scale-factor errors per axis (config "
                 "imu.scale_factor_states; summary.json scale_factors)");
  fuse->add_option("--calibration", args->calibration, "sensor calibration JSON from 'imunav calibrate' (applied to the samples)");
  fuse->add_option("--ros-topic", args->ros_topics,
                   "ROS 2 bag: the topic of a stream, imu=NAME, mag=NAME, gnss=NAME or reference=NAME (an Odometry as truth.csv; repeatable; default: chosen by "
                   "message type, docs/ros2.md)");
  fuse->add_flag("--report", args->report, "also write OUT_DIR/report.html (as 'imunav report OUT_DIR')");
  fuse->add_flag("--force", args->force,
                 "write into an OUT_DIR that already holds a run, a dataset or other files (an earlier run's files are removed)");
  out.push_back({fuse, [args] { return run_fuse(*args); }});
}

}  // namespace imunav::cli
