// Run configuration: every key of configs/default.json, with its default and unit.
// configs/README.md documents each key; load_config() rejects unknown keys and wrong types.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace imunav {

// insfilterMARG process noises: variances per IMU sample at IMUSampleRate (see fusion/process_noise.hpp).
struct ProcessNoiseConfig {
  Eigen::Vector3d gyroscope_noise = Eigen::Vector3d::Constant(1e-4);           // (rad/s)^2
  Eigen::Vector3d accelerometer_noise = Eigen::Vector3d::Constant(1.0);       // (m/s^2)^2
  Eigen::Vector3d gyroscope_bias_noise = Eigen::Vector3d::Constant(1e-10);     // (rad/s)^2
  Eigen::Vector3d accelerometer_bias_noise = Eigen::Vector3d::Constant(1e-7);  // (m/s^2)^2
  Eigen::Vector3d geomagnetic_vector_noise = Eigen::Vector3d::Constant(1e-9);  // uT^2
  Eigen::Vector3d magnetometer_bias_noise = Eigen::Vector3d::Constant(1e-6);   // uT^2
};

struct ImuConfig {
  double saturation_accel_m_s2 = 0.0;   // accelerometer range: |component| >= this is saturated (0: unknown)
  double saturation_gyro_rad_s = 0.0;   // gyro range: |component| >= this is saturated (0: unknown)
  // The optional scale-factor states (fusion ScaleFactors layout: imunav fuse and the tuner with
  // scale_factor_states, imunav online --scale-factors): initial 1-sigma of the relative scale
  // errors and their random walks (variance added per nominal sample).
  bool scale_factor_states = false;
  double scale_sigma_gyro = 0.01, scale_sigma_accel = 0.01;
  double scale_noise_gyro = 1e-12, scale_noise_accel = 1e-12;
};

struct GnssConfig {
  bool enabled = true;
  bool use_velocity = true;
  int min_fix = 3;                      // contract fix code; rows below are not fused (counted)
  double position_noise_scale = 1.0;    // multiplies the reported h_acc / v_acc
  double velocity_noise_scale = 1.0;    // multiplies the reported s_acc
  double default_h_acc_m = 3.0;         // 1-sigma when a row reports no h_acc
  double default_v_acc_m = 5.0;         // 1-sigma when a row reports no v_acc
  double default_s_acc_m_s = 0.3;       // 1-sigma when a row reports no s_acc
  double gate_probability = 0.9999;     // chi-square gate on the innovation (1 disables)
  int reset_after_gated = 3;            // consecutive gated fixes after which the position is reset to GNSS (0: never)
  double time_offset_s = 0.0;           // receiver latency: a fix stamped t describes t - time_offset_s
  double velocity_lag_s = 0.0;          // and its velocity t - time_offset_s - velocity_lag_s (receiver smoothing)
  // Receiver latency estimated by the engine (engine/src/gnss_latency.hpp) when time_offset_s is 0:
  // maximum likelihood over forward passes of the first window of the recording, applied only
  // when a likelihood-ratio test at this p-value finds it.
  bool estimate_time_offset = true;
  double time_offset_max_s = 0.4;       // the latencies searched: [-max/4, max]
  double time_offset_window_s = 300.0;  // the passes run over this long from the first fix
  double time_offset_p_value = 0.001;   // chance of applying an offset to a receiver without latency
  // Correlated position errors (engine/src/gnss_correlation.hpp): a forward pass over the first
  // ten minutes compares the fix-to-fix changes with the reported accuracies; when they are much
  // smaller and grow with the lag (errors correlated over many fixes), the position noise is
  // raised so that the fixes of one correlation time carry the information of about one.
  // With estimate_correlation when correlation_noise_scale is 1; the factor it applies goes here.
  bool estimate_correlation = true;
  double correlation_noise_scale = 1.0;  // multiplies the position noise as position_noise_scale does
};

// The magnetometer and its judge (engine/mag_judge.hpp): before the run trusts the magnetometer,
// its field magnitude and inclination are compared with the World Magnetic Model and, once
// moving with a GNSS heading, its heading with the filter's; within the tolerance it is used,
// between the tolerance and the limit de-weighted (its noise raised to cover the error found),
// beyond the limit switched off.
struct MagConfig {
  bool enabled = true;
  double noise_ut = 2.0;                // 1-sigma per axis
  double gate_probability = 0.999;
  bool judge = true;                    // false: used as given, unjudged
  double judge_window_s = 2.0;          // robust statistics: median per window, then over windows
  double magnitude_tolerance_pct = 10.0;
  double magnitude_limit_pct = 25.0;
  double inclination_tolerance_deg = 5.0;
  double inclination_limit_deg = 15.0;
  double heading_tolerance_deg = 2.0;
  double heading_limit_deg = 5.0;
  double heading_min_speed_m_s = 2.0;   // the heading is compared only while moving faster
  // A known hard-iron bias (body axes) and its 1-sigma: the bias state starts there. Used when every
  // sigma is > 0; it replaces the judge's own fit (the tuner freezes the judge's fit this way).
  Eigen::Vector3d bias_ut = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_sigma_ut = Eigen::Vector3d::Zero();
  bool bias_known() const { return (bias_sigma_ut.array() > 0).all(); }
};

struct InitConfig {
  double still_window_s = 1.0;          // leveling window at the start
  std::string heading_source = "auto";  // auto | mag | course | fixed
  double heading_deg = 0.0;             // used when heading_source = fixed
  double course_min_speed_m_s = 0.2;    // GNSS speed above which fixes are used for the alignment
  double alignment_min_dv_m_s = 1.0;    // velocity change the GNSS alignment needs (root sum square)
  double alignment_max_sigma_yaw_deg = 5.0;  // the GNSS alignment waits until its yaw is this good
  double sigma_roll_pitch_deg = 2.0;
  double sigma_yaw_deg = 30.0;          // after magnetometer or course alignment
  double sigma_velocity_m_s = 0.5;
  double sigma_gyro_bias_deg_s = 0.5;
  double sigma_accel_bias_m_s2 = 0.2;
  double sigma_mag_field_ut = 0.5;     // the World Magnetic Model is known to a few hundred nT
  double sigma_mag_bias_ut = 20.0;
};

struct ReferenceConfig {
  bool set = false;                     // false: the first fused GNSS fix is the reference
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
};

struct SmootherConfig {
  bool enabled = true;                  // Rauch-Tung-Striebel smoothing over the forward filter
  int checkpoint_samples = 4000;        // IMU samples per replayed segment (memory vs. time)
  // Not a configuration key (tests): false keeps one node per propagation sub-step instead of
  // one per interval between updates and rows (fusion/rts.hpp); the same results to rounding.
  bool merge_intervals = true;
};

struct OutputConfig {
  double rate_hz = 0.0;                 // 0: one row per IMU sample
  bool extra_columns = true;            // biases and field after the contract columns
  // Not a configuration key (set by a caller, never read or written): ascending times (s) the
  // caller interpolates the output at. When not empty, rows only at the IMU epochs that bracket
  // each time (the last epoch before it and the first at or after it; the first or the last
  // epoch for a time outside the IMU span), so that interpolating between the two gives exactly
  // what the rows of every epoch would; rate_hz is then ignored. The truth runs of the tuner.
  std::vector<double> at_times_s;
};

// Motion aids (engine/src/motion_aids.hpp). Zero-velocity / zero-angular-rate updates while a
// still detector over a trailing window of IMU samples says the device is still.
struct ZuptConfig {
  bool enabled = false;                 // also switched on by vehicle.enabled and walking.enabled
  double window_s = 0.5;                // trailing window of the still detector
  double accel_std_m_s2 = 0.15;         // still: std of |f| over the window below this
  double accel_gravity_tol_m_s2 = 0.5;  // still: | mean |f| - g | below this
  double gyro_rad_s = 0.05;             // still: mean |w| over the window below this
  double max_speed_m_s = 3.0;           // no ZUPT while the estimated speed is above this
  double velocity_noise_m_s = 0.02;     // ZUPT 1-sigma per axis
  bool zaru = true;                     // also the zero-angular-rate update of the gyro bias
  double rate_noise_rad_s = 0.005;      // ZARU 1-sigma per axis of the window-mean rate
  double update_rate_hz = 10.0;         // updates per second while still
  double gate_probability = 1.0;        // chi-square gate (1: none; a still device has no velocity)
  double aided_gate_probability = 0.9999;  // the gate while GNSS aids (a position fused within aided_window_s)
  double aided_window_s = 2.0;
};

// Land vehicle: non-holonomic constraint while moving; stops by ZUPT.
struct VehicleConfig {
  bool enabled = false;
  Eigen::Vector3d mount_rpy_deg = Eigen::Vector3d::Zero();  // IMU body attitude in the vehicle frame
  double lateral_noise_m_s = 0.1;       // 1-sigma of the lateral velocity
  double vertical_noise_m_s = 0.1;      // 1-sigma of the vertical velocity
  double min_speed_m_s = 1.0;           // applied above this speed (filter estimate)
  bool estimate_mount = true;           // mount_rpy_deg from the GNSS-aided reference pass when it can be (engine/platform.hpp)
  double still_accel_change_m_s2 = 0.2;  // still (also without a platform aid while GNSS aids) needs the mean f within this of its value at the start of the still period
  double axle_offset_m = 1.5;           // 1-sigma of the IMU's distance to the rear axle: lateral noise grows by |w_z| times it
  double update_rate_hz = 10.0;
  double gate_probability = 0.9999;
};

// Pedestrian (handheld) walking: step detection and a per-step heading-frame velocity.
struct WalkingConfig {
  bool enabled = false;
  double peak_threshold_m_s2 = 0.3;     // a step: the smoothed |f| this far above its 1 s mean
  double smoothing_s = 0.2;             // moving average of |f| before the peak search
  double min_step_interval_s = 0.25;    // peaks closer than this are one step
  double max_step_interval_s = 1.2;     // longer intervals: a pause (the step gets the running period)
  std::string step_length_model = "weinberg";  // weinberg | fixed
  double weinberg_k = 0.45;             // L = K (amax - amin)^(1/4), accelerations in m/s^2
  double step_length_m = 0.7;           // L when step_length_model = fixed
  double speed_noise_m_s = 0.15;        // 1-sigma of the forward speed L / period
  double lateral_noise_m_s = 0.15;      // 1-sigma of the lateral speed (0)
  double vertical_noise_m_s = 1.0;      // 1-sigma of the vertical speed (0): at the step instant it is the gait's bob, not 0
  double gate_probability = 0.9999;
};

// Platform detection (engine/platform.hpp): unless vehicle or walking mode is configured, the
// GNSS-aided reference pass and the step detector tell a land vehicle (velocity along one body
// axis, little roll) from a walker (a step cadence) from anything else, and the matching aid is
// switched on by itself.
struct PlatformConfig {
  bool detect = true;                   // false: no aid unless vehicle.enabled / walking.enabled
  double min_moving_s = 20.0;           // moving time (with a known heading) a decision needs
  double vehicle_min_speed_m_s = 3.0;   // the vehicle test looks at samples faster than this
  double vehicle_max_lateral_ratio = 0.1;  // median |v across the forward axis| / |v| of a vehicle
  double vehicle_max_roll_deg = 8.0;    // 90th percentile of |roll about the forward axis| of a vehicle
  double vehicle_min_still_fraction = 0.5;  // of the time below 0.3 m/s (10 s or more): a vehicle stands still, a multicopter hovers
  double walking_min_fraction = 0.5;    // share of the moving windows with a step cadence
  double walking_max_speed_m_s = 3.0;   // faster is not walking
  double walking_max_axis_offset_deg = 30.0;  // the device's x axis within this of the walking direction (median)
  bool walking_aid = true;              // a detected walker gets the walking aid ...
  double walking_gnss_gap_s = 15.0;     // ... its step update only this long after the last fused GNSS fix
};

struct Config {
  double imu_sample_rate_hz = 0.0;      // 0: estimated from the IMU time stamps (median)
  std::string frame = "NED";            // NED | ENU for the n,e,d / vn,ve,vd columns of the facade
  std::string start_utc;                // overrides dataset.json start_utc when not empty
  // The engine may use a second thread (the same results): the smoother replays the next
  // segment while it smooths one, the forward start-up runs during the GNSS latency search.
  bool second_thread = true;
  // The forward pass of `imunav fuse --no-smooth`: host (the batch pass, engine/src/pass.cpp) or
  // online (the online engine firmware runs, from the host's setup: engine/src/online_run.cpp).
  std::string forward_engine = "online";
  ProcessNoiseConfig process_noise;
  ImuConfig imu;
  GnssConfig gnss;
  MagConfig mag;
  InitConfig init;
  ReferenceConfig reference;
  OutputConfig output;
  SmootherConfig smoother;
  ZuptConfig zupt;
  VehicleConfig vehicle;
  WalkingConfig walking;
  PlatformConfig platform;
};

}  // namespace imunav
