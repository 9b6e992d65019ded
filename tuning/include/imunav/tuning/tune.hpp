// Automatic noise tuning of the filter (22 states, or 28 with imu.scale_factor_states) with Ceres Solver.
//
// Parameters: the six insfilterMARG process noises (process_noise.*, tuned as one value per key:
// the geometric mean of the three axes, whose ratios are kept) and the measurement noises
// (gnss.position_noise_scale, gnss.velocity_noise_scale: scales of the reported accuracies;
// gnss.default_h_acc_m, default_v_acc_m, default_s_acc_m_s when a stream reports none;
// mag.noise_ut; the motion aids' zupt.velocity_noise_m_s, zupt.rate_noise_rad_s,
// vehicle.lateral_noise_m_s, vehicle.vertical_noise_m_s, walking.speed_noise_m_s,
// walking.lateral_noise_m_s, walking.vertical_noise_m_s; with imu.scale_factor_states the scale
// states' priors and random walks imu.scale_sigma_gyro, scale_sigma_accel, scale_noise_gyro,
// scale_noise_accel). All are optimised as u = ln(value)
// between bounds (tunable_parameters()), except gnss.time_offset_s and gnss.velocity_lag_s (the
// receiver latency and its velocity's own lag, which may be zero or negative): u = value / 0.1 s.
// The default set (default_tune_parameters) has the aids' noises when the base switches the aids
// on, the scale states' random walks when it carries them; the two delays and the scale states'
// priors only on request.
//
// Every cost evaluation runs engine::fuse() over each dataset with the gates disabled
// (gate_probability = 1), no divergence resets (reset_after_gated = 0) and the initial heading
// frozen (init.heading_source = fixed at the heading, and its sigma, that the start values give:
// the GNSS in-motion alignment is a discrete decision that depends on the noises), so that the set
// of fused updates does not depend on the parameters and the cost is smooth. If the tuned values
// move a heading by more than half its sigma, the headings are frozen again and a second round
// runs. The same first run per dataset also holds the receiver's delays (the engine's latency
// estimate, when the base estimates it and gnss.time_offset_s is not tuned), the GNSS correlation
// factor and the magnetometer verdict (DatasetCost says what was held). The output configuration
// keeps the base's gates, heading source and estimations. Derivatives are
// finite differences in u with an absolute step (TuneOptions::log_step: the same relative
// change of every parameter whatever its magnitude), forward ones for the Jacobian of the truth
// residuals (TuneOptions::central_differences), central ones for the truth-free gradient; the
// perturbed runs of all datasets are run in parallel threads.
//
// With a reference (every dataset has truth.csv): least squares over per-epoch residuals, like
// MATLAB's tune() but as a vector instead of one RMS scalar: at each truth epoch inside the IMU
// time span the position error (NED, m) times position_weight, the velocity error (m/s) times
// velocity_weight when truth has velocity, and the attitude error (rotation vector, deg) times
// attitude_weight when truth has attitude. One Ceres residual block per dataset (Ceres evaluates
// the blocks in parallel), Levenberg-Marquardt trust region with the bounds as
// SetParameterLowerBound / SetParameterUpperBound. The cost is Ceres' 0.5 * sum r^2. The
// trajectory is the output of TuneOptions::objective: the forward filter by default (one pass per
// evaluation), the smoothed one on request (the smoother's replays cost several passes; on the
// first 131 s of rtk-drive-a 88 s of CPU against 6 s). The output configuration keeps the base's
// smoother setting.
//
// Without a reference (truth_free): the negative log-likelihood of the innovations of all fused
// updates (GNSS position, GNSS velocity, magnetometer, motion aids), sum of ln det S + r^T S^-1 r, from the
// fuse summary (StreamCounts::nll_sum) of the forward filter (the smoother is switched off). It
// is a scalar that can be negative, so it is not a sum of squares (adding a constant and taking
// the square root would leave Gauss-Newton a rank-1 Hessian and a step that aims at the constant):
// it is minimised with ceres::GradientProblemSolver (L-BFGS, Wolfe line search)
// on a FirstOrderFunction whose gradient is the same central difference. GradientProblem has no
// bounds, so the solver works on z with u = c + h tanh(z / h) (c, h the centre and half-width of
// [ln lower, ln upper]): every z is inside the bounds, the map is smooth and du/dz = 1 at the
// centre.
//
// Regularisation (maximum a posteriori instead of maximum likelihood): every parameter has a
// log-normal prior about its start value, sigma = TuneOptions::prior_decades (2 decades by default),
// so a parameter moves only as far as the data pay for it. Truth-free, the NLL is -2 ln L of
// independent (whitened) innovations and the prior adds sum ((u - u0) / sigma_u)^2. With a
// reference, the residuals are errors correlated over seconds, not independent samples: dataset d
// is treated as m_d = span_d / error_correlation_s independent errors of unknown variance, whose
// profile -ln L = (m_d / 2) ln(sum r^2) is linearised at the start, so its residuals are scaled
// by sqrt(m_d / sum r0^2) and Ceres' 0.5 sum r^2 over them is m_d / 2 at the start; the prior is a
// ceres::NormalPrior block (residuals (u - u0) / sigma_u). Without it a single drive of a few
// minutes over-fits: the noises that smooth that realisation of the GNSS errors best are driven to
// their bounds (process noises of 1e-12) and do worse on another drive (tests/tuning/tune.cpp).
// TuneResult::cost_before / cost_after and the datasets' costs are the unregularised costs.
//
// Consistency (TuneOptions::consistency_weight, plausible_bounds; assess()): a filter is only
// useful if its sigmas describe its errors. Minimising the errors or the NLL alone does not
// ensure that: against truth, inflating the GNSS noise smooths the forward trajectory of a drive
// whose IMU errors the filter does not model (rtk-drive-a: position_noise_scale 2.3, RMS error /
// RMS sigma 0.40); truth-free, the innovations cannot tell a slowly wandering receiver error from
// the motion, so a phone-grade drive pulled position_noise_scale to 0.029 (sigmas 13-27x too
// small). So (1) each judged stream's mean NIS outside [0.625, 1.6] x dof and, with truth, the RMS
// horizontal error / RMS sigma outside [0.87, 1.15] are penalised quadratically in the log of the
// ratio (0 inside: the data decide there; truth-free weighted per update like the NLL, with truth
// like the m_d errors); (2) truth-free, the GNSS accuracy scales have a plausible range [0.5, 5]
// (a flat prior with steep walls, then clamped): the receiver's own accuracy estimate is what
// describes its total error, trusted to within 2x optimistic to 5x pessimistic. A parameter that
// ends at a bound is listed in TuneResult::bounds_hit with a warning. The judged streams are the
// sensors' and those of the motion aids whose noises are tuned: an aid's pseudo-measurement noise
// is a conservative bound, its mean NIS far below its dof whatever the process noises, and
// penalising it drove them 2-4 decades stiffer on the real drive. After tuning, assess() of
// every dataset (and of validate()'s) reports errors, RMS error / RMS sigma and each stream's
// mean NIS for the start and the tuned configuration; warnings name those outside [0.7, 1.5] and
// [0.5, 2] x dof.
//
// Identifiability: the innovations resolve a noise only where it shows in them. On a simulated
// drive with a 10 Hz RTK-grade receiver (0.005 m/s velocity) the gyro and accelerometer noise
// densities come out close to the truth from 10x off (tests/tuning/tune.cpp, docs/validation.md);
// with a consumer receiver the process noises trade off against the GNSS noise scales, and
// parameters that end at a bound are reported (TunedParameter::at_bound, TuneResult::warnings).
//
// Library code: throws (std::invalid_argument for bad options, std::runtime_error from the
// engine), never exits; progress goes to TuneOptions::on_iteration.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/analysis/evaluate.hpp"
#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"

namespace imunav::engine {
struct FuseSummary;
}  // namespace imunav::engine

namespace imunav::tuning {

struct TunableInfo {
  std::string key;   // configuration key, e.g. "process_noise.gyroscope_noise"
  std::string unit;
  double lower = 0, upper = 0;  // bounds of the value
  double linear_unit = 0;       // 0: optimised as ln(value); > 0: as value / linear_unit
};
// Every tunable parameter, in the order they are reported.
const std::vector<TunableInfo>& tunable_parameters();
// The full key of `name` (a full key or its last component, e.g. "gyroscope_noise");
// std::invalid_argument listing the names otherwise.
std::string tunable_key(const std::string& name);

// The current value of a tunable parameter in `c` (vectors: the geometric mean of the axes), and
// setting it (vectors: scaled to the new geometric mean, or all axes = value when one is 0).
double get_parameter(const imunav::Config& c, const std::string& key);
void set_parameter(imunav::Config& c, const std::string& key, double value);

// The default parameter set for these datasets: the process noises (the magnetometer ones only
// with magnetometer data), the GNSS position and velocity noise (the scale when every row reports
// its accuracy, else the defaults) when there is GNSS, mag.noise_ut when there is a magnetometer.
std::vector<std::string> default_tune_parameters(const std::vector<imunav::Dataset>& data, const imunav::Config& base);

struct TuneIteration {
  int iteration = 0;
  double cost = 0;
  bool successful = true;
  std::vector<double> values;  // the parameter values (same order as TuneResult::params)
};

// Which output the truth cost and the reported errors are of: the forward filter (what a
// real-time run gives; each evaluation is one pass) or the Rauch-Tung-Striebel smoothed output
// (what `imunav fuse` writes by default; each evaluation replays the pass, several times the cost).
// Truth-free, the cost is always the forward filter's innovations; the objective chooses the
// output whose errors and sigmas are reported.
enum class Objective { forward, smoothed };
const char* to_string(Objective o);
// "forward" | "smoothed"; std::invalid_argument otherwise.
Objective objective_from_string(const std::string& name);

struct TuneOptions {
  std::vector<std::string> params;  // names (tunable_key); empty: default_tune_parameters()
  bool truth_free = false;
  Objective objective = Objective::forward;
  int max_iterations = 30;
  int threads = 0;                  // 0: std::thread::hardware_concurrency()
  double log_step = 1e-2;           // finite-difference step in u (ln(value), or value / linear_unit)
  // Truth mode: the Jacobian from central differences (2 n perturbed runs) instead of forward
  // ones (n runs). Truth-free the gradient is always central (L-BFGS' line search needs it exact).
  bool central_differences = false;
  double position_weight = 1.0;     // residual per m
  double velocity_weight = 1.0;     // per m/s
  double attitude_weight = 0.1;     // per deg: 10 deg weigh like 1 m
  // Regularisation (see the header comment): the standard deviation, in decades of the value, of
  // a log-normal prior on every parameter about its start value (linear parameters: prior_decades
  // x ln 10 x linear_unit); 0: none (maximum likelihood / plain least squares).
  double prior_decades = 2.0;
  // Truth mode: the per-epoch errors of a filter are correlated over about this time; a dataset
  // weighs like (IMU time span / error_correlation_s) independent errors against the prior.
  double error_correlation_s = 10.0;
  // What the data must pay for the tuned values to be handed out: the optimised objective must
  // fall by at least significance x (Akaike's) one unit of -ln L per tuned parameter (with truth;
  // truth-free the objective is -2 ln L: two). Fitting k parameters to pure noise lowers -ln L by
  // k / 2 on average. 0: any gain is handed out.
  double significance = 1.0;
  // Honesty (see "Consistency" in the header comment). plausible_bounds: truth-free, the scales
  // of receiver-reported accuracies (gnss.position_noise_scale, gnss.velocity_noise_scale) stay in
  // [plausible_scale_lower, plausible_scale_upper] instead of the table's [0.01, 100].
  // consistency_weight: the weight of the penalties on a stream's mean NIS outside
  // [0.625, 1.6] x dof and, with truth, on the RMS horizontal error / RMS sigma outside
  // [0.87, 1.15]; 0: none.
  bool plausible_bounds = true;
  double plausible_scale_lower = 0.5, plausible_scale_upper = 5.0;
  double consistency_weight = 1.0;
  std::function<void(const TuneIteration&)> on_iteration;
};

struct TunedParameter {
  std::string key, unit;
  double start = 0, value = 0, lower = 0, upper = 0;
  double optimised = 0;   // where the optimiser ended, handed out (value) or not (value = start)
  bool at_bound = false;  // within 1 % (in ln) of a bound
  bool plausible_bound = false;  // lower / upper are the plausible range (TuneOptions::plausible_bounds)
};

// The innovations of one measurement stream of a run: consistent when the mean NIS per update is
// its degrees of freedom (nis_ratio about 1; the tuner warns outside [0.5, 2]).
struct StreamConsistency {
  std::string stream;       // io::to_string(EventStream): gnss_position, gnss_velocity, mag, zupt, zaru, nhc, step
  std::size_t updates = 0;  // fused updates
  double dof = 0;           // mean degrees of freedom per update
  double mean_nis = 0;      // mean NIS of the fused updates
  double nis_ratio() const { return dof > 0 ? mean_nis / dof : NAN; }
};

// One run of a configuration as the chosen output (Objective), the gates as configured: errors
// against truth (epochs = 0 without truth), how honest its sigmas are, and its innovations.
struct Consistency {
  analysis::ErrorStats errors;
  // RMS horizontal error / RMS horizontal 1-sigma (sqrt(sigma_n^2 + sigma_e^2)) over the truth
  // epochs: 1 when the reported sigmas describe the errors, > 1 over-confident. NaN without truth.
  double error_to_sigma = NAN;
  std::vector<StreamConsistency> streams;  // those with fused updates
};
Consistency assess(const imunav::Dataset& data, const imunav::Config& config, Objective objective);
// One sentence per figure of c outside its band (error_to_sigma [0.7, 1.5], nis_ratio [0.5, 2]),
// each starting with `what`. A stream's NIS is judged for the sensors (GNSS, magnetometer) and for
// the motion aids whose noises are among `tuned_keys`: an aid's pseudo-measurement noise is a
// conservative bound whose NIS sits far below its dof by design (it is still in c.streams).
std::vector<std::string> consistency_warnings(const Consistency& c, const std::string& what,
                                              const std::vector<std::string>& tuned_keys = {});

struct DatasetCost {
  std::string name;
  double cost_before = 0, cost_after = 0;  // truth: 0.5 sum r^2; truth-free: NLL (validation: 0)
  std::size_t updates = 0;                 // fused updates (truth-free) or residuals (truth)
  bool has_truth = false;
  Consistency before, after;  // the start and the tuned configuration (assess())
  // What the tuner held this dataset at (estimated once with the start values when the base
  // estimates them): the receiver's delays and the GNSS correlation factor.
  double time_offset_s = 0, velocity_lag_s = 0, correlation_noise_scale = 1;
};

struct TuneResult {
  imunav::Config config;  // the base configuration with the tuned values (gates as in the base)
  std::vector<TunedParameter> params;
  std::string cost_kind;  // "truth" (0.5 sum of squared weighted residuals) | "nll" (sum over datasets)
  double cost_before = 0, cost_after = 0;  // unregularised
  double prior_decades = 0;  // TuneOptions::prior_decades used
  double prior_cost = 0;     // the prior's term at the result, in the units of the optimised objective
  // The optimised objective (the scaled costs, the consistency penalties and the prior) at the
  // start and at the result: it falls, where the unregularised cost may rise to buy honest sigmas.
  double objective_before = 0, objective_after = 0;
  double objective_optimised = 0;  // at the optimiser's end, whether handed out or not
  Objective objective = Objective::forward;
  std::vector<DatasetCost> datasets;
  // validate(): the held-out datasets with the start and the tuned configuration.
  std::vector<DatasetCost> validation;
  std::vector<std::string> bounds_hit;  // keys of the parameters that ended at a bound
  int iterations = 0;
  int rounds = 0;           // 2 when the tuned noises moved an initial heading and it was tuned again
  std::size_t filter_runs = 0;
  std::string termination;  // Ceres' message
  double run_time_s = 0;
  double imu_sample_rate_hz = 0;  // fs of the first dataset (for the identified figures)
  std::vector<std::string> warnings;
};

TuneResult tune(const std::vector<imunav::Dataset>& data, const imunav::Config& base, const TuneOptions& opt);

// Fuses every dataset with the start and with the tuned configuration (assess(), r.objective) and
// fills r.validation; adds a warning to r.warnings for every dataset whose horizontal RMS error
// grew, whose error-to-sigma ratio left [0.7, 1.5] or whose mean NIS left [0.5, 2] x dof.
void validate(TuneResult& r, const std::vector<imunav::Dataset>& data, const imunav::Config& start, int threads = 0);

// The configuration used inside the tuner: GNSS and magnetometer gates off (the motion aids keep
// theirs), no divergence resets, no platform detection (the tuner holds the detected aid), no
// latency estimation (gnss.time_offset_s is a parameter of its own).
imunav::Config tuning_config(const imunav::Config& c);
// The truth-free cost of one configuration on one dataset (tuning_config()): the sum of
// ln det S + r^T S^-1 r over all fused updates; `updates` receives their number. (The tuner
// itself sums the sensors' updates and those of the aids whose noises it tunes.)
double negative_log_likelihood(const imunav::Dataset& data, const imunav::Config& config, std::size_t* updates = nullptr);
// Errors of a fused run against data.truth (the configuration as given, gates and smoother
// included); `summary` receives the run's summary.
analysis::ErrorStats truth_errors(const imunav::Dataset& data, const imunav::Config& config,
                                  engine::FuseSummary* summary = nullptr);

// The equivalent sensor figures in datasheet units with the simulator's names (configs/sensors):
// gyro_noise_density = sqrt(GyroscopeNoise / fs) rad/s/sqrt(Hz), accel_noise_density (m/s^2/sqrt(Hz)),
// gyro_bias_random_walk = sqrt(GyroscopeBiasNoise * fs) rad/s^2/sqrt(Hz), accel_bias_random_walk
// (m/s^3/sqrt(Hz)); one number when the three axes agree, else [x, y, z]. Plus the measurement noises.
nlohmann::json identified_sensor_figures(const imunav::Config& c, double fs);

// The tuned configuration file: io::config_to_json(result.config) plus "tuning_report" (ignored by
// io::load_config): identified figures, parameters, cost before / after, iterations, datasets.
nlohmann::json tuned_config_json(const TuneResult& r);

}  // namespace imunav::tuning
