// Runs the error-state filter over a whole dataset: sensor-to-body rotation, reference
// location, gravity and geomagnetic field from the earth models, initial alignment,
// time-ordered merging of IMU / magnetometer / GNSS, output epochs and a summary of what
// was fused, gated or skipped (nothing is dropped without being counted).
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/io/run_csv.hpp"
#include "imunav/io/trajectory_writer.hpp"
#include "imunav/earth/earth.hpp"
#include "imunav/engine/mag_judge.hpp"
#include "imunav/engine/platform.hpp"
#include "imunav/engine/scale_factors.hpp"

namespace imunav::engine {

// What happened to the rows of one measurement stream.
struct StreamCounts {
  std::size_t input = 0;          // rows in the file
  std::size_t fused = 0;          // accepted updates
  std::size_t gated = 0;          // rejected by the chi-square gate
  std::size_t failed = 0;         // numerical failure (innovation covariance not positive definite)
  std::size_t below_min_fix = 0;  // GNSS rows with fix < gnss.min_fix
  std::size_t outside_imu = 0;    // before the first or after the last IMU sample
  std::size_t before_alignment = 0;  // GNSS velocity while heading was not yet known (used to align)
  std::size_t disabled = 0;       // stream switched off by configuration
  std::size_t excluded = 0;       // magnetometer samples in spans the judge found off the model
  std::size_t resets = 0;         // divergence resets: state restarted from the measurement
  double nis_sum = 0;             // sum of the NIS of the fused updates (mean ~ 3 when consistent)
  double nll_sum = 0;             // sum of ln det S + r^T S^-1 r of the fused updates
};

struct ImuCounts {
  std::size_t input = 0;
  std::size_t used = 0;
  std::size_t gaps = 0;       // intervals longer than 1.5 nominal intervals
  double max_gap_s = 0;
  double max_gap_at_t = 0;
  std::size_t saturated = 0;  // samples at or above imu.saturation_* (raw sensor axes)
};

// What the filter did about a fault (events.csv) and the normalised innovation of every GNSS
// position / velocity, magnetometer or motion-aid update, fused or gated (innovations.csv):
// the row types and both file formats are io's (io/run_csv.hpp).
using io::EventKind;
using io::EventStream;
using io::FuseEvent;
using io::Innovation;
using io::to_string;
constexpr std::size_t kMaxEvents = 100000;  // more are counted in FuseSummary::events_dropped

struct FilterCounts {
  std::size_t covariance_repairs = 0;  // covariance found non-finite / not positive and repaired
};

struct Alignment {
  double t = 0;                 // time of the initial state (first IMU sample)
  bool still = false;           // the leveling window looked stationary
  // How roll and pitch were found: still (the mean specific force at rest), specific_force (the
  // same in motion: right only without acceleration) or velocity_increments (the first fixes'
  // velocities against the gyro-integrated specific force, a start in motion).
  std::string leveling = "still";
  double leveling_residual_deg = NAN;  // velocity_increments: the fit's RMS residual as an angle
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;
  std::string heading_source;   // mag | course (GNSS in-motion alignment) | fixed
  // How a course alignment found the heading: velocity_increments (GNSS velocity), displacement
  // (fixes against the free-yaw frame's displacement after a start at rest: any mounting) or
  // body_x (the chord's course taken as the IMU x axis's heading), start_fit (a start in motion:
  // the leveling's fit of the first fixes' velocities, when they turned or changed speed enough);
  // empty for the other sources.
  std::string course_method;
  double heading_t = 0;         // when the heading became known
  bool heading_known = false;
  double heading_sigma_deg = 0;  // 1-sigma of the initial heading
  std::string velocity_source = "rest";  // rest | gnss (a start in motion: the first fixes' velocity)
  double speed_m_s = 0;                  // initial horizontal speed
};

// Can the run be trusted (engine/verdict.hpp): ok | degraded | failed, with the reasons.
struct Verdict {
  std::string status = "ok";
  std::vector<std::string> reasons;  // one sentence each, the worst first; empty when ok
};

// The receiver latency the engine estimated (gnss.estimate_time_offset; engine/src/gnss_latency.hpp):
// the offset of the best forward-pass likelihood of the GNSS innovations over the first
// gnss.time_offset_window_s, applied only when significant.
struct GnssLatencyEstimate {
  // off (gnss.estimate_time_offset false) | known (gnss.time_offset_s given) | no_gnss |
  // applied | not_applied (reason says why)
  std::string status = "off";
  std::string reason;
  double value_s = NAN;      // the best offset found (a fix stamped t describes t - value_s)
  double sigma_s = NAN;      // its 1-sigma from the curvature of the likelihood
  double nll_gain = NAN;     // negative log-likelihood (ln det S + NIS, summed) at 0 minus at value_s
  double threshold = NAN;    // the gain the likelihood-ratio test asks for (chi-square, 1 dof)
  std::size_t updates = 0;   // GNSS updates compared: the same epochs in every pass, a gated one at the gate
  std::size_t gated_at_zero = 0, gated_at_value = 0;  // of those, gated at offset 0 and at value_s
  std::size_t passes = 0;    // forward passes over the window
  double window_s = 0;       // the recording time the passes covered
  double run_time_s = 0;     // wall time of the estimation
  // The velocity's own lag against the IMU (engine/src/gnss_velocity_lag.hpp), found first from
  // the pass at offset 0: no_velocity | too_few | not_significant | significant. When significant, the position
  // offset above is searched with the velocity held at it, and what the velocity lags behind the
  // applied position offset is applied as gnss.velocity_lag_s (velocity_lag_s; 0 when within
  // 3 sigma of it).
  std::string velocity_status = "no_velocity";
  double velocity_value_s = NAN, velocity_sigma_s = NAN, velocity_gain = NAN;
  std::size_t velocity_fixes = 0;
  double velocity_lag_s = 0;
  std::size_t velocity_dropped = 0;  // fixes that lost their velocity to the re-timing (no neighbour)
};

// Whether the GNSS position errors are correlated over many fixes (gnss.estimate_correlation;
// engine/src/gnss_correlation.hpp): the variogram of the fixes against the filter's velocity,
// normalised by the reported accuracies (1: white and honest), at one fix interval and at ten.
struct GnssCorrelationEstimate {
  // off (gnss.estimate_correlation false) | no_gnss | applied | not_applied (reason says why)
  std::string status = "off";
  std::string reason;
  double fix_interval_s = NAN;  // median interval of the position updates
  std::size_t pairs = 0;        // pairs of consecutive fixes (no gap) compared
  double lag_s[2] = {NAN, NAN};        // one fix interval and kLongLag fix intervals
  double ratio[2] = {NAN, NAN};        // mean squared change / its value for white errors of the reported sigmas
  double ratio_sigma[2] = {NAN, NAN};  // the ratios' standard errors
  double correlation_s = NAN;   // the first-order Gauss-Markov correlation time that explains ratio[1]
  double noise_scale = 1;       // the factor applied to the position noise's 1-sigma (1: none)
  double window_s = 0;          // the recording time the pass covered
  double run_time_s = 0;
};

struct FuseSummary {
  earth::Geodetic reference;
  std::string reference_source;  // config | first_fix | none
  std::string start_utc;
  double decimal_year = 0;
  std::string magnetic_model;     // the World Magnetic Model of the date (WMM2015v2, WMM2020, WMM2025)
  double gnss_time_offset_s = 0;  // the offset applied to the fix time stamps (configured or estimated)
  GnssLatencyEstimate gnss_time_offset_estimate;
  GnssCorrelationEstimate gnss_correlation_estimate;
  double imu_sample_rate_hz = 0;
  double gravity_m_s2 = 0;
  Eigen::Vector3d field_ned_ut = Eigen::Vector3d::Zero();
  double declination_deg = 0;
  Alignment alignment;
  MagJudgement mag_judge;  // is the magnetometer fit to steer the heading (engine/mag_judge.hpp)
  PlatformDecision platform;  // which motion aid, detected or configured (engine/platform.hpp)
  ImuCounts imu;
  StreamCounts mag, gnss_position, gnss_velocity;
  // Motion aids (config zupt / vehicle / walking): input = updates tried (steps: steps detected;
  // steps.disabled: detected but not fused, heading unknown or forward axis near the vertical).
  StreamCounts zupt, zaru, nhc, steps;
  std::size_t still_periods = 0;  // times the still detector went from moving to still
  FilterCounts filter;
  ScaleFactorEstimate scale_factors;  // imu.scale_factor_states (scale_factors.hpp)
  std::vector<FuseEvent> events;  // in time order, at most kMaxEvents
  std::size_t events_dropped = 0;
  std::vector<Innovation> innovations;  // in time order, every accepted or gated update (32 bytes each)
  std::size_t output_rows = 0;
  double run_time_s = 0;
  std::vector<std::string> warnings;
  Verdict verdict;  // judged at the end of fuse()
};

// False when the run had no GNSS fix and no configured reference: its positions are relative to
// the start (p_ned), its rows have no lat / lon / alt (NaN: empty cells in trajectory.csv),
// summary.json's "reference" only {"source": "none"}, and nothing can be scored against truth.
inline bool has_geodetic_reference(const FuseSummary& s) { return s.reference_source != "none"; }
// Such a run's verdict is at least degraded, with the reason analysis::kNoGeodeticReference.

nlohmann::json summary_to_json(const FuseSummary& s);

// events.csv and innovations.csv (io/run_csv.hpp), each written to PATH.tmp and renamed.
using io::write_events_csv;
using io::write_innovations_csv;

// fusion::repair_covariance() (fusion/covariance_repair.hpp) on the engine's covariance: checks
// the cheap necessary conditions of a covariance (finite, positive diagonal, every 2x2
// principal minor non-negative); when one fails, makes P symmetric with finite entries and
// eigenvalues >= floor and returns true. The engine runs it after every update.
bool repair_covariance(Eigen::Matrix<double, 21, 21>& P, double floor = 1e-30);

using RowSink = std::function<void(const imunav::TrajectoryRow&)>;
// Called with the fraction done (0..1) about every percent; with the smoother, 0..0.5 is the
// forward pass and 0.5..1 the backward (smoothing) pass.
using Progress = std::function<void(double)>;

// Fuses `data` with `config`; every output epoch goes to `sink`. Throws InputError naming the
// recording (data.dir) for data that cannot be fused (fewer than two IMU samples, no IMU sample
// interval, an init.heading_source the data cannot serve).
FuseSummary fuse(const imunav::Dataset& data, const imunav::Config& config, const RowSink& sink,
                 const Progress& progress = nullptr);

// Reads DATASET_DIR, fuses it and writes OUT_DIR/trajectory.csv, OUT_DIR/summary.json,
// OUT_DIR/events.csv, OUT_DIR/innovations.csv and the map files OUT_DIR/trajectory.geojson and
// OUT_DIR/trajectory.kml (io/geojson_writer.hpp, io/kml_writer.hpp; each written to a temporary FILE.tmp and renamed;
// nothing else is written).
// Creates OUT_DIR if needed.
FuseSummary fuse_to_directory(const std::string& dataset_dir, const imunav::Config& config, const std::string& out_dir,
                              const Progress& progress = nullptr);

// As fuse_to_directory() for a dataset already in memory (e.g. decoded from a device log);
// `source` names it in summary.json ("dataset"). Besides summary_to_json(), summary.json holds
// what reproduces the run: "imunav_version", "config" (the full configuration used) and, when
// not empty, "command_line" (the command that ran it, as typed).
FuseSummary fuse_dataset_to_directory(const imunav::Dataset& data, const std::string& source, const imunav::Config& config,
                                      const std::string& out_dir, const Progress& progress = nullptr,
                                      const std::string& command_line = "");

}  // namespace imunav::engine
