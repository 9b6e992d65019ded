// Sensor error models of the simulator: IMU (gyroscope + accelerometer), magnetometer, GNSS.
// configs/sensors/README.md documents every JSON key; the presets there are datasheet figures.
//
// IMU, per axis, in the sensor's own axes (units u: rad/s for the gyro, m/s^2 for the accel):
//   y_k = Q( sat( (I + diag(s) + M) x_k + b_fixed + b_on + b_bi,k + b_rw,k + n_k ) )
//   x_k     the true average of the rate / specific force over the sample interval (exact_imu)
//   s       scale-factor error (ppm * 1e-6); M misalignment / cross-axis (small angles, rad,
//           zero diagonal)
//   b_fixed a known constant bias; b_on turn-on bias, drawn once per run ~ N(0, sigma^2)
//   b_bi    bias instability. The key is the Allan-deviation floor B (the datasheet's "in-run
//           bias stability"), realised either as
//             gauss_markov: one first-order Gauss-Markov process with correlation time T
//               (bias_instability_correlation_s) and stationary sigma = B / 0.6174, so that the
//               peak of its Allan deviation (at tau = 1.89 T) is B; or
//             flicker: a sum of Gauss-Markov processes with equal variances and correlation
//               times spaced by sqrt(10) from flicker_min_correlation_s to
//               bias_instability_correlation_s (a 1/f spectrum in between, Allan deviation flat
//               within a few %), scaled so that the Allan deviation's maximum is B.
//           Each process starts in its stationary distribution.
//   b_rw    bias random walk K: b_rw,k = b_rw,k-1 + K sqrt(dt) w_k  (ADEV K sqrt(tau/3))
//   n_k     white noise of density N: per-sample sigma N sqrt(fs)    (ADEV N / sqrt(tau))
//   sat     clamp to +-range; Q rounding to a multiple of the LSB (quantisation)
// Time stamps: nominal k / fs plus white jitter (time_jitter_s, 1-sigma, clipped to +-0.4/fs):
// the samples are taken on the regular grid, only their stamps are noisy. Missing samples:
// each sample starts a gap with missing_sample_probability; a gap drops 1..missing_burst_samples
// consecutive samples (uniform). The error processes run on through gaps.
//
// Magnetometer (sensor axes, uT):  y = Q( sat( W_soft (m_s + d_b) + b_hard + n ) )
//   m_s the WMM2025 field at the true position and date rotated into the sensor axes, d_b the
//   disturbance episodes active at t (an offset vector in NED or in body axes over a window),
//   W_soft the soft-iron matrix, b_hard the hard-iron bias, n white noise (uT per sample).
//
// GNSS (antenna position and velocity): each fix at t = k / rate reports the truth at
//   t - latency, plus errors: position N, E ~ horizontal_sigma_m, D ~ vertical_sigma_m and
//   velocity ~ velocity_sigma_m_s per axis (white, or first-order Gauss-Markov with
//   correlation_s for the position), times sigma_scale inside "degraded" windows; with
//   outlier_probability a fix gets an extra offset of magnitude U(outlier_min_m, outlier_max_m)
//   in a uniformly random 3D direction. No fixes inside outage windows or before first_fix_s.
//   With vertical_velocity false only vn, ve are written (vd empty), as NMEA RMC / VTG and
//   phones give them.
//   Reported h_acc, v_acc, s_acc: the reported_* values (default: the true sigmas) times
//   reported_accuracy_factor (< 1: an optimistic receiver) and the degradation scale.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "imunav/fusion/process_noise.hpp"
#include "imunav/sim/random.hpp"

namespace imunav::sim {

// ---- IMU -----------------------------------------------------------------------------------

enum class BiasInstabilityModel { GaussMarkov, Flicker };

// One sensor triad (gyroscope: u = rad/s; accelerometer: u = m/s^2); every vector is per axis.
struct TriadModel {
  Eigen::Vector3d noise_density = Eigen::Vector3d::Zero();     // u/sqrt(Hz)
  Eigen::Vector3d bias_instability = Eigen::Vector3d::Zero();  // u, Allan-deviation floor
  Eigen::Vector3d bias_random_walk = Eigen::Vector3d::Zero();  // u/s/sqrt(Hz)
  Eigen::Vector3d turn_on_bias = Eigen::Vector3d::Zero();      // u, 1-sigma of the per-run constant
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();              // u, fixed constant bias
  Eigen::Vector3d scale_factor_ppm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();      // rad, off-diagonal only
  Eigen::Vector3d range = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());  // u
  Eigen::Vector3d lsb = Eigen::Vector3d::Zero();               // u, 0: not quantised
};

struct ImuModel {
  std::string name, description, datasheet, notes;
  double rate_hz = 100;
  TriadModel gyro, accel;
  BiasInstabilityModel bias_instability_model = BiasInstabilityModel::GaussMarkov;
  double bias_instability_correlation_s = 100;
  double flicker_min_correlation_s = 1;
  double time_jitter_s = 0;
  double missing_sample_probability = 0;
  int missing_burst_samples = 1;
};

// The Gauss-Markov processes that realise a triad's bias instability (empty when B = 0).
struct GaussMarkovTerm {
  double correlation_s;
  Eigen::Vector3d sigma;  // stationary 1-sigma per axis
};
std::vector<GaussMarkovTerm> bias_instability_terms(const ImuModel& m, const Eigen::Vector3d& bias_instability);

// The Allan deviation the model should produce on axis `axis` of the gyro (gyro = true) or
// the accelerometer at averaging time tau: white noise, quantisation, bias instability and
// random walk combined (the turn-on and fixed biases do not show).
double model_allan_deviation(const ImuModel& m, bool gyro, int axis, double tau_s);

// Process noise in insfilterMARG semantics (fusion/process_noise.hpp) that matches the model
// at its rate fs: GyroscopeNoise = N_g^2 fs + lsb^2/12 and GyroscopeBiasNoise = (K_g^2 + sum of
// 2 sigma_j^2 / T_j over the bias-instability processes) / fs (a Gauss-Markov bias seen by the
// filter as the random walk with the same short-term growth); accelerometer alike. The
// magnetometer entries keep their defaults.
fusion::ProcessNoise<double> matching_process_noise(const ImuModel& m);

// The stochastic state of one IMU during a run.
class ImuErrorModel {
 public:
  // Draws the turn-on biases and the initial (stationary) bias-instability states.
  ImuErrorModel(const ImuModel& m, std::uint64_t seed);

  // One sample: the true interval averages (sensor axes) in, the measured values out. Then
  // advances the bias processes by one sample interval 1 / rate_hz.
  void measure(const Eigen::Vector3d& f_true, const Eigen::Vector3d& w_true, Eigen::Vector3d& f_meas,
               Eigen::Vector3d& w_meas);

  // Current total biases (fixed + turn-on + instability + random walk), for tests and reports.
  Eigen::Vector3d gyro_bias() const { return gyro_.bias(); }
  Eigen::Vector3d accel_bias() const { return accel_.bias(); }
  const Eigen::Vector3d& gyro_turn_on_bias() const { return gyro_.turn_on; }
  const Eigen::Vector3d& accel_turn_on_bias() const { return accel_.turn_on; }
  const ImuModel& model() const { return model_; }
  Rng& rng() { return rng_; }

 private:
  struct Triad {
    Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
    Eigen::Vector3d fixed = Eigen::Vector3d::Zero(), turn_on = Eigen::Vector3d::Zero();
    Eigen::Vector3d white_sigma = Eigen::Vector3d::Zero(), rw_step_sigma = Eigen::Vector3d::Zero();
    Eigen::Vector3d rw = Eigen::Vector3d::Zero();
    std::vector<double> gm_a;                  // e^(-dt/T_j)
    std::vector<Eigen::Vector3d> gm_drive, gm;  // drive sigma sigma_j sqrt(1 - a_j^2), state
    Eigen::Vector3d range, lsb;
    Eigen::Vector3d bias() const;
    Eigen::Vector3d measure(const Eigen::Vector3d& x, Rng& rng);
  };
  static Triad make_triad(const ImuModel& m, const TriadModel& t, Rng& rng);

  ImuModel model_;
  Rng rng_;
  Triad gyro_, accel_;
};

// ---- Magnetometer --------------------------------------------------------------------------

struct MagDisturbance {
  double start_s = 0, end_s = 0;                          // active for start_s <= t < end_s
  Eigen::Vector3d offset_ut = Eigen::Vector3d::Zero();
  bool body_frame = false;                                // false: NED (an external anomaly)
};

struct MagModel {
  std::string name, description, datasheet, notes;
  double rate_hz = 50;
  Eigen::Vector3d noise_ut = Eigen::Vector3d::Zero();      // 1-sigma per sample
  Eigen::Vector3d hard_iron_ut = Eigen::Vector3d::Zero();
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  Eigen::Vector3d range_ut = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d lsb_ut = Eigen::Vector3d::Zero();
  std::vector<MagDisturbance> disturbances;
};

// The disturbance offsets active at t: the sum of the NED ones and of the body ones.
void mag_disturbance(const MagModel& m, double t, Eigen::Vector3d& ned_ut, Eigen::Vector3d& body_ut);

class MagErrorModel {
 public:
  MagErrorModel(const MagModel& m, std::uint64_t seed) : model_(m), rng_(seed) {}
  // The true field in sensor axes (disturbances included) in, the measurement out.
  Eigen::Vector3d measure(const Eigen::Vector3d& m_sensor_ut);
  const MagModel& model() const { return model_; }

 private:
  MagModel model_;
  Rng rng_;
};

// ---- GNSS ----------------------------------------------------------------------------------

struct TimeSpan {
  double start_s = 0, end_s = 0;  // start_s <= t < end_s
  bool contains(double t) const { return t >= start_s && t < end_s; }
};

struct GnssDegradation {
  TimeSpan span;
  double sigma_scale = 1;
};

struct GnssModel {
  std::string name, description, datasheet, notes;
  double rate_hz = 1;
  double horizontal_sigma_m = 2;  // per horizontal axis (north, east), 1-sigma
  double vertical_sigma_m = 4;
  double velocity_sigma_m_s = 0.05;  // per axis
  double correlation_s = 0;          // 0: white position errors
  double reported_h_acc_m = std::numeric_limits<double>::quiet_NaN();    // NaN: horizontal_sigma_m
  double reported_v_acc_m = std::numeric_limits<double>::quiet_NaN();    // NaN: vertical_sigma_m
  double reported_s_acc_m_s = std::numeric_limits<double>::quiet_NaN();  // NaN: velocity_sigma_m_s
  double reported_accuracy_factor = 1;
  double latency_s = 0;
  double first_fix_s = 0;
  int fix = 3;
  bool velocity = true;
  bool vertical_velocity = true;  // false: vn,ve only, vd empty (NMEA RMC / VTG, phones)
  double outlier_probability = 0;
  double outlier_min_m = 10, outlier_max_m = 50;
  std::vector<TimeSpan> outages;
  std::vector<GnssDegradation> degraded;

  bool in_outage(double t) const;
  double sigma_scale(double t) const;  // product of the active degradations' scales (1 outside)
};

class GnssErrorModel {
 public:
  GnssErrorModel(const GnssModel& m, std::uint64_t seed);
  struct Errors {
    Eigen::Vector3d position_ned = Eigen::Vector3d::Zero();  // m, includes the outlier offset
    Eigen::Vector3d velocity_ned = Eigen::Vector3d::Zero();  // m/s
    double h_acc_m = 0, v_acc_m = 0, s_acc_m_s = 0;          // reported
    bool outlier = false;
  };
  // The errors of the fix at t; call once per fix slot k / rate_hz, also inside outages
  // (the correlated error runs on).
  Errors next(double t);
  const GnssModel& model() const { return model_; }

 private:
  GnssModel model_;
  Rng rng_;
  Eigen::Vector3d correlated_ = Eigen::Vector3d::Zero();  // unit-variance GM state
  bool started_ = false;
};

// ---- JSON (configs/sensors/*.json, configs/sensors/README.md) --------------------------------
//
// A preset file is one object with the model keys and optional "type" ("imu" | "magnetometer"
// | "gnss"), "name", "description", "datasheet", "notes" (string or array of strings). In a
// scenario a sensor is a preset name ("adis16505-2": the file adis16505-2.json in the preset
// directories), a path ending in .json, or an object with an optional "preset" and any model
// keys, which override the preset's. Strict: unknown keys, wrong types and values out of range
// are imunav::InputError naming the file and the key path.

// Where preset names are looked up, in order.
struct PresetDirs {
  std::vector<std::string> dirs;
};
// The shipped presets: $IMUNAV_SENSOR_DIR when set, else configs/sensors of the source tree.
std::string default_sensor_dir();

ImuModel load_imu_preset(const std::string& path);
MagModel load_mag_preset(const std::string& path);
GnssModel load_gnss_preset(const std::string& path);

// A scenario's sensor entry `j` (string or object) at key path `path` of file `source`.
ImuModel imu_from_json(const nlohmann::json& j, const std::string& source, const std::string& path,
                       const PresetDirs& dirs);
MagModel mag_from_json(const nlohmann::json& j, const std::string& source, const std::string& path,
                       const PresetDirs& dirs);
GnssModel gnss_from_json(const nlohmann::json& j, const std::string& source, const std::string& path,
                         const PresetDirs& dirs);

}  // namespace imunav::sim
