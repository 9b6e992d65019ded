// imunav online: a recording through the online engine (online/, what firmware runs), pushed
// sample by sample as it would arrive, to trajectory.csv + summary.json; optionally the replay
// stream for the Cortex-M4 (bench/mcu/run.sh --replay).
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "log_input.hpp"
#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/exit_codes.hpp"
#include "imunav/base/files.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/io/config_loader.hpp"
#include "imunav/io/dataset_reader.hpp"
#include "imunav/io/output_dir.hpp"
#include "imunav/io/trajectory_writer.hpp"

namespace imunav::cli {
namespace {

namespace fs = std::filesystem;

struct OnlineArgs {
  std::string dataset, config_path, out, stream;
  bool single = false, quiet = false, force = false, no_mag = false, vehicle = false, walking = false;
  bool scale_factors = false, host_setup = false, filter_rows = false;
  double arrival = 0.1, horizon = 0.25, output_rate = -1;
};

nlohmann::json counts_json(const online::SensorCounts& c) {
  return {{"received", c.received}, {"fused", c.fused}, {"gated", c.gated},
          {"late", c.late},         {"dropped", c.dropped}, {"refused", c.refused}};
}

int run_online_command(const OnlineArgs& a) {
  imunav::Config config = a.config_path.empty() ? io::default_config() : io::load_config(a.config_path);
  if (a.scale_factors) config.imu.scale_factor_states = true;
  if (config.imu.scale_factor_states && !a.stream.empty())
    throw std::invalid_argument("--scale-factors (imu.scale_factor_states) cannot go with --stream: the replay stream is "
                                "for the C API, which runs the 22-state filter");
  if (a.no_mag) config.mag.enabled = false;
  if (a.vehicle) config.vehicle.enabled = true;
  if (a.walking) config.walking.enabled = true;
  if (a.output_rate >= 0) config.output.rate_hz = a.output_rate;
  std::string out = a.out;
  if (out.empty()) out = (fs::path("imunav-out") / (fs::path(a.dataset).lexically_normal().filename().string() + "-online")).string();
  if (!a.stream.empty()) io::check_output_file(a.stream, a.force);
  const io::OutputDir out_dir(out, io::OutputKind::run, a.force);
  imunav::Dataset data;
  if (fs::is_regular_file(a.dataset) || io::is_phone_export(a.dataset) || io::is_ros2_bag_dir(a.dataset)) {
    io::InputOptions input = input_options(a.quiet);
    input.messages.takes = "online takes a dataset directory, a Sensor Logger export folder, an IMUnav .BIN / logger "
                           "CSV, a PX4 ULog or a ROS 2 bag";
    data = io::open_input(a.dataset, input).dataset;
  } else {
    data = io::read_dataset(a.dataset);
    if (!a.quiet)
      for (const auto& w : data.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  engine::OnlineRunOptions opt;
  opt.single_precision = a.single || !a.stream.empty();
  opt.gnss_arrival_delay_s = a.arrival;
  opt.horizon_s = a.horizon;
  opt.stream_path = a.stream;
  opt.scale_factor_states = config.imu.scale_factor_states;
  opt.host_setup = a.host_setup;
  opt.filter_rows = a.filter_rows;
  if (a.host_setup && !a.stream.empty())
    throw std::invalid_argument("--host-setup cannot go with --stream: the replay stream is for the C API, which starts "
                                "by itself");
  const std::string traj = (fs::path(out) / "trajectory.csv").string();
  io::TrajectoryWriter writer(traj, config.output.extra_columns);
  const double t0 = data.imu.empty() ? 0 : data.imu.front().t, span = data.imu.empty() ? 0 : data.imu.back().t - t0;
  int last = -1;
  const engine::OnlineRunSummary s = engine::run_online(data, config, opt, [&](const TrajectoryRow& r) {
    writer.write(r);
    if (a.quiet || !(span > 0)) return;
    const int pct = static_cast<int>((r.t - t0) / span * 10) * 10;
    if (pct != last) std::fprintf(stderr, "online %3d %%\n", pct);
    last = pct;
  });
  writer.close();
  const online::Counts& c = s.counts;
  nlohmann::json j;
  j["engine"] = "online";
  j["precision"] = opt.single_precision ? "float" : "double";
  j["dataset"] = a.dataset;
  j["command_line"] = command_line();
  j["horizon_s"] = s.config.horizon_s;
  j["rows"] = opt.filter_rows ? "filter" : "output";
  j["gnss_arrival_delay_s"] = opt.gnss_arrival_delay_s;
  j["imu_sample_rate_hz"] = s.config.imu_rate_hz;
  j["output_rows"] = s.rows;
  j["first_navigating_t"] = std::isfinite(s.first_navigating_t) ? nlohmann::json(s.first_navigating_t) : nlohmann::json();
  j["field_n_ut"] = {s.config.field_n_uT[0], s.config.field_n_uT[1], s.config.field_n_uT[2]};
  j["counts"] = {{"imu", counts_json(c.imu)},
                 {"mag", counts_json(c.mag)},
                 {"gnss_position", counts_json(c.gnss_position)},
                 {"gnss_velocity", counts_json(c.gnss_velocity)},
                 {"gnss_not_pushed", s.gnss_not_pushed},
                 {"imu_processed", c.imu_processed},
                 {"imu_gaps", c.imu_gaps},
                 {"alignment_only", c.alignment_only},
                 {"gnss_while_leveling", c.while_leveling},
                 {"gnss_pending_at_end", s.gnss_pending},
                 {"mag_pending_at_end", s.mag_pending},
                 {"zupt", c.zupt},
                 {"zupt_gated", c.zupt_gated},
                 {"zaru", c.zaru},
                 {"mag_suspended", c.mag_suspended},
                 {"vehicle", c.vehicle},
                 {"steps", c.steps},
                 {"steps_fused", c.steps_fused},
                 {"position_resets", c.position_resets},
                 {"covariance_repairs", c.covariance_repairs},
                 {"motion_leveled", c.motion_leveled},
                 {"motion_leveled_heading", c.motion_leveled_heading}};
  // The delayed filter's updates per stream (its observer), as fuse's summary.json counts them.
  {
    const engine::OnlineNoteCounts& n = s.notes;
    auto stream = [](const engine::OnlineStreamNotes& k) {
      const double fused = static_cast<double>(k.fused);
      return nlohmann::json{{"fused", k.fused},
                            {"gated", k.gated},
                            {"failed", k.failed},
                            {"resets", k.resets},
                            {"mean_nis", k.fused ? k.nis_sum / fused : 0.0},
                            {"mean_dof", k.fused ? static_cast<double>(k.dof_sum) / fused : 0.0}};
    };
    j["updates"] = {{"gnss_position", stream(n.gnss_position)},
                    {"gnss_velocity", stream(n.gnss_velocity)},
                    {"mag", stream(n.mag)},
                    {"zupt", stream(n.zupt)},
                    {"zaru", stream(n.zaru)},
                    {"vehicle", stream(n.vehicle)},
                    {"steps", stream(n.steps)},
                    {"covariance_repairs", n.covariance_repairs},
                    {"events", {{"recorded", s.events.size()}, {"dropped", s.events_dropped}}}};
  }
  const std::string events_path = (fs::path(out) / "events.csv").string();
  const std::string innovations_path = (fs::path(out) / "innovations.csv").string();
  j["events"] = events_path;
  j["innovations"] = innovations_path;
  if (s.scale_factors.estimated) j["scale_factors"] = engine::scale_factors_json(s.scale_factors);
  if (s.host_setup.used) {
    const engine::OnlineHostSetup& h = s.host_setup;
    j["host_setup"] = {{"seeded", h.seeded},
                       {"heading_source", h.heading_source},
                       {"platform", h.platform},
                       {"mount_rpy_deg", {h.mount_rpy_deg.x(), h.mount_rpy_deg.y(), h.mount_rpy_deg.z()}},
                       {"gnss_time_offset_s", h.time_offset_s},
                       {"gnss_velocity_lag_s", h.velocity_lag_s},
                       {"gnss_correlation_noise_scale", h.correlation_noise_scale},
                       {"mag", h.mag},
                       {"mag_excluded_samples", h.mag_excluded}};
  }
  j["warnings"] = s.warnings;
  if (!a.stream.empty()) j["replay_stream"] = a.stream;
  write_file_atomic((fs::path(out) / "summary.json").string(), j.dump(1) + "\n");
  io::write_events_csv(s.events, events_path);
  io::write_innovations_csv(s.innovations, innovations_path);
  std::printf("trajectory: %s (%zu rows)\nsummary:    %s\nevents:     %s\ninnovations: %s\n", traj.c_str(), s.rows,
              (fs::path(out) / "summary.json").string().c_str(), events_path.c_str(), innovations_path.c_str());
  if (!a.stream.empty()) std::printf("replay stream: %s\n", a.stream.c_str());
  if (!a.quiet) {
    std::fprintf(stderr,
                 "gnss position: %u in, %u fused, %u gated, %u late, %u dropped, %u while leveling, %u used for the "
                 "alignment only, %zu pending at the end; %u resets\n",
                 c.gnss_position.received, c.gnss_position.fused, c.gnss_position.gated, c.gnss_position.late,
                 c.gnss_position.dropped, c.while_leveling, c.alignment_only, s.gnss_pending, c.position_resets);
    std::fprintf(stderr, "gnss velocity: %u in, %u fused, %u gated\n", c.gnss_velocity.received, c.gnss_velocity.fused,
                 c.gnss_velocity.gated);
    std::fprintf(stderr, "magnetometer:  %u in, %u fused, %u gated, %u judged implausible, %u late, %u dropped (queue full)\n",
                 c.mag.received, c.mag.fused, c.mag.gated, c.mag_suspended, c.mag.late, c.mag.dropped);
    std::fprintf(stderr, "zupt: %u updates, %u gated; vehicle: %u updates; steps: %u detected, %u fused\n", c.zupt,
                 c.zupt_gated, c.vehicle, c.steps, c.steps_fused);
    // Consistency at a glance: 1 when the innovations are as large as the filter expects.
    auto per_dof = [](const engine::OnlineStreamNotes& k) { return k.dof_sum ? k.nis_sum / static_cast<double>(k.dof_sum) : NAN; };
    std::fprintf(stderr, "mean NIS / dof (1 when consistent): gnss position %.2f, gnss velocity %.2f, magnetometer %.2f\n",
                 per_dof(s.notes.gnss_position), per_dof(s.notes.gnss_velocity), per_dof(s.notes.mag));
    if (s.scale_factors.estimated) {
      const engine::ScaleFactorEstimate& k = s.scale_factors;
      std::fprintf(stderr,
                   "scale factors (%% , +- 1 sigma): gyro %.2f %.2f %.2f (+- %.2f %.2f %.2f), accel %.2f %.2f %.2f (+- %.2f "
                   "%.2f %.2f)\n",
                   100 * k.gyro.x(), 100 * k.gyro.y(), 100 * k.gyro.z(), 100 * k.gyro_sigma.x(), 100 * k.gyro_sigma.y(),
                   100 * k.gyro_sigma.z(), 100 * k.accel.x(), 100 * k.accel.y(), 100 * k.accel.z(),
                   100 * k.accel_sigma.x(), 100 * k.accel_sigma.y(), 100 * k.accel_sigma.z());
    }
    if (s.host_setup.used) {
      const engine::OnlineHostSetup& h = s.host_setup;
      std::fprintf(stderr,
                   "host setup: %s; platform %s; GNSS latency %.3f s, velocity lag %.3f s, position noise x %.2f; "
                   "magnetometer %s (%zu samples cut out)\n",
                   h.seeded ? ("started from the host's alignment (heading from " + h.heading_source + ")").c_str()
                            : "the engine aligned by itself",
                   h.platform.c_str(), h.time_offset_s, h.velocity_lag_s, h.correlation_noise_scale, h.mag.c_str(),
                   h.mag_excluded);
    }
    for (const auto& w : s.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  if (!std::isfinite(s.first_navigating_t)) {
    std::fprintf(stderr, "error: the online engine never found its heading: the trajectory has no usable attitude\n");
    return imunav::exit_code::kRunFailed;
  }
  if (!data.truth.empty() && s.rows > 0) {
    print_errors("the truth", io::read_trajectory(traj), data.truth, data.info.gnss_lever_arm_b);
  }
  return imunav::exit_code::kOk;
}

}  // namespace

void add_online_command(CLI::App& app, Commands& out) {
  auto a = std::make_shared<OnlineArgs>();
  auto* cmd = app.add_subcommand("online",
                                 "run a recording through the online engine (what firmware runs: forward, sample by "
                                 "sample, measurements inside a delayed horizon) into trajectory.csv and summary.json");
  cmd->add_option("DATASET", a->dataset, "dataset directory or a device log, as for 'imunav fuse'")->required();
  cmd->add_option("--config", a->config_path, "JSON configuration (the keys the online engine has are used)");
  cmd->add_option("--out", a->out, "output directory (default imunav-out/<dataset name>-online)");
  cmd->add_flag("--float", a->single, "single precision, as on the Cortex-M4 (default double)");
  cmd->add_option("--stream", a->stream,
                  "also write the replay stream for bench/mcu/run.sh --replay to this file (implies --float)");
  cmd->add_option("--gnss-arrival", a->arrival, "fixes are pushed this many seconds after their time stamp (default 0.1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--horizon", a->horizon, "the engine's delayed fusion horizon, s (default 0.25)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--output-rate", a->output_rate, "output rate in Hz (0: every IMU sample)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-mag", a->no_mag, "do not fuse the magnetometer");
  cmd->add_flag("--vehicle", a->vehicle, "land vehicle: lateral and vertical velocity zero while moving");
  cmd->add_flag("--walking", a->walking,
                "walking: a per-step speed update in GNSS outages longer than walking.gnss_gap (15 s)")
      ->excludes("--vehicle");
  cmd->add_flag("--scale-factors", a->scale_factors,
                "estimate the IMU's scale-factor errors too (27 error states instead of 21; config imu.scale_factor_states; not "
                "with --stream)");
  cmd->add_flag("--host-setup", a->host_setup,
                "first the setup 'imunav fuse' makes from the whole recording (GNSS latency and correlation, the "
                "magnetometer judge, the platform and mounting, the alignment's initial state), then the online "
                "engine from that state: the two engines' forward runs compared on equal terms");
  cmd->add_flag("--filter-rows", a->filter_rows,
                "rows from the delayed filter at its own time (every measurement up to it applied, as 'imunav fuse "
                "--no-smooth' writes them), not the output predicted to the newest sample that firmware reads");
  cmd->add_flag("-q,--quiet", a->quiet, "no progress or counts on stderr");
  cmd->add_flag("--force", a->force, "write into an OUT_DIR that already holds a run (and replace --stream)");
  out.push_back({cmd, [a] { return run_online_command(*a); }});
}

}  // namespace imunav::cli
