#include <imunav/io/config_loader.hpp>

#include <imunav/io/csv.hpp>
#include <imunav/io/dataset_reader.hpp>

#include "imunav/base/strict_json.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <system_error>
#include <variant>

namespace imunav::io {
namespace {

using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { number, integer, boolean, string, vector3 };

using Ref = std::variant<double& (*)(Config&), int& (*)(Config&), bool& (*)(Config&), std::string& (*)(Config&),
                         Eigen::Vector3d& (*)(Config&)>;

using Range = strict_json::Bounds;

// A range in messages and in the key reference: as Bounds::text(), but numbers in their shortest
// round-trip form and a closed integer range as "lo..hi".
std::string range_text(const Range& r, bool integer) {
  if (r.lo == -kInf && r.hi == kInf) return "";
  if (r.hi == kInf) return std::string(r.lo_open ? "> " : ">= ") + format_number(r.lo);
  if (r.lo == -kInf) return std::string(r.hi_open ? "< " : "<= ") + format_number(r.hi);
  if (integer && !r.lo_open && !r.hi_open) return format_number(r.lo) + ".." + format_number(r.hi);
  return std::string("in ") + (r.lo_open ? "(" : "[") + format_number(r.lo) + ", " + format_number(r.hi) +
         (r.hi_open ? ")" : "]");
}

const Range kAny{};
const Range kNonNegative{0.0, kInf, false, false};
const Range kPositive{0.0, kInf, true, false};
const Range kProbability{0.0, 1.0, true, false};
const Range kLatitude{-90.0, 90.0, false, false};
const Range kLongitude{-180.0, 360.0, false, true};
const Range kFix{0.0, 6.0, false, false};
const Range kAngle{-360.0, 360.0, false, false};
const Range kTimeOffset{-10.0, 10.0, false, false};

struct Entry {
  const char* key;
  Kind kind;
  Ref ref;
  Range range;
  std::vector<std::string> choices;  // for strings: the allowed values (empty: any)
  bool iso8601;                      // for strings: empty or ISO 8601
  const char* unit;
  const char* description;
};

#define IMUNAV_REF(T, member) static_cast<T& (*)(Config&)>([](Config& c) -> T& { return c.member; })

const std::vector<Entry>& table() {
  using V = Eigen::Vector3d;
  static const std::vector<Entry> t = {
      {"imu_sample_rate_hz", Kind::number, IMUNAV_REF(double, imu_sample_rate_hz), kNonNegative, {}, false, "Hz",
       "IMU sample rate fs at which the process noises are defined (insfilterMARG IMUSampleRate); 0: estimated "
       "from the median IMU time step"},
      {"frame", Kind::string, IMUNAV_REF(std::string, frame), kAny, {"NED", "ENU"}, false, "",
       "axes of the n,e,d / vn,ve,vd outputs of the library facade"},
      {"start_utc", Kind::string, IMUNAV_REF(std::string, start_utc), kAny, {}, true, "",
       "UTC date/time of the data (ISO 8601) for the geomagnetic model; overrides dataset.json start_utc when "
       "not empty"},
      {"forward_engine", Kind::string, IMUNAV_REF(std::string, forward_engine), kAny, {"host", "online"}, false, "",
       "the forward pass without the smoother: host (the batch engine's pass) or online (the online engine that "
       "firmware runs, started from the host's setup; online/README.md)"},
      {"second_thread", Kind::boolean, IMUNAV_REF(bool, second_thread), kAny, {}, false, "",
       "the engine may use a second thread, with the same results: the smoother replays the next segment while "
       "it smooths one, and the forward start-up runs during the GNSS latency search (the tuner and imunav batch "
       "with more than one job run without it)"},

      {"process_noise.gyroscope_noise", Kind::vector3, IMUNAV_REF(V, process_noise.gyroscope_noise), kNonNegative,
       {}, false, "(rad/s)^2", "GyroscopeNoise: variance of the gyro white noise per IMU sample, N_g^2 * fs"},
      {"process_noise.accelerometer_noise", Kind::vector3, IMUNAV_REF(V, process_noise.accelerometer_noise),
       kNonNegative, {}, false, "(m/s^2)^2",
       "AccelerometerNoise: variance of the accelerometer white noise per IMU sample, N_a^2 * fs"},
      {"process_noise.gyroscope_bias_noise", Kind::vector3, IMUNAV_REF(V, process_noise.gyroscope_bias_noise),
       kNonNegative, {}, false, "(rad/s)^2",
       "GyroscopeBiasNoise: variance of the gyro bias random-walk step per IMU sample, K_g^2 / fs"},
      {"process_noise.accelerometer_bias_noise", Kind::vector3,
       IMUNAV_REF(V, process_noise.accelerometer_bias_noise), kNonNegative, {}, false, "(m/s^2)^2",
       "AccelerometerBiasNoise: variance of the accelerometer bias random-walk step per IMU sample, K_a^2 / fs"},
      {"process_noise.geomagnetic_vector_noise", Kind::vector3,
       IMUNAV_REF(V, process_noise.geomagnetic_vector_noise), kNonNegative, {}, false, "uT^2",
       "GeomagneticVectorNoise: additive variance per IMU sample of the NED geomagnetic field state"},
      {"process_noise.magnetometer_bias_noise", Kind::vector3, IMUNAV_REF(V, process_noise.magnetometer_bias_noise),
       kNonNegative, {}, false, "uT^2",
       "MagnetometerBiasNoise: additive variance per IMU sample of the magnetometer bias state"},

      {"imu.saturation_accel_m_s2", Kind::number, IMUNAV_REF(double, imu.saturation_accel_m_s2), kNonNegative, {},
       false, "m/s^2",
       "accelerometer range: samples with any component at or above it in magnitude are counted as saturated "
       "(summary counts.imu.saturated, events.csv); 0: range unknown, not checked"},
      {"imu.saturation_gyro_rad_s", Kind::number, IMUNAV_REF(double, imu.saturation_gyro_rad_s), kNonNegative, {},
       false, "rad/s",
       "gyro range: samples with any component at or above it in magnitude are counted as saturated; 0: range unknown, "
       "not checked"},
      {"imu.scale_factor_states", Kind::boolean, IMUNAV_REF(bool, imu.scale_factor_states), kAny, {}, false, "",
       "carry the gyro's and the accelerometer's relative scale-factor errors per axis as six more error states "
       "(27 instead of the 21 of insfilterMARG's 22-state layout), forward and smoothed; summary.json "
       "scale_factors gives the estimates (imunav fuse --scale-factors; imunav online --scale-factors reads the "
       "same priors)"},
      {"imu.scale_sigma_gyro", Kind::number, IMUNAV_REF(double, imu.scale_sigma_gyro), kPositive, {}, false, "-",
       "initial 1-sigma of each gyro axis's relative scale-factor error, for the optional scale-factor states "
       "(imu.scale_factor_states, imunav online --scale-factors; 0.01 = 1 %, the order of a consumer MEMS gyro's tolerance; a tactical-grade "
       "IMU's few hundred ppm want less)"},
      {"imu.scale_sigma_accel", Kind::number, IMUNAV_REF(double, imu.scale_sigma_accel), kPositive, {}, false, "-",
       "the same for the accelerometer"},
      {"imu.scale_noise_gyro", Kind::number, IMUNAV_REF(double, imu.scale_noise_gyro), kNonNegative, {}, false, "-",
       "random walk of the gyro scale-factor states: variance added per IMU sample at imu_sample_rate_hz"},
      {"imu.scale_noise_accel", Kind::number, IMUNAV_REF(double, imu.scale_noise_accel), kNonNegative, {}, false, "-",
       "the same for the accelerometer"},

      {"gnss.enabled", Kind::boolean, IMUNAV_REF(bool, gnss.enabled), kAny, {}, false, "",
       "fuse gnss.csv positions"},
      {"gnss.use_velocity", Kind::boolean, IMUNAV_REF(bool, gnss.use_velocity), kAny, {}, false, "",
       "also fuse the GNSS velocity vn,ve,vd where a row has it"},
      {"gnss.min_fix", Kind::integer, IMUNAV_REF(int, gnss.min_fix), kFix, {}, false, "",
       "contract fix code (0 none, 2 2D, 3 3D, 4 DGNSS, 5 RTK float, 6 RTK fixed); rows with a lower fix are "
       "not fused (counted)"},
      {"gnss.position_noise_scale", Kind::number, IMUNAV_REF(double, gnss.position_noise_scale), kPositive, {},
       false, "", "multiplies the reported h_acc and v_acc"},
      {"gnss.velocity_noise_scale", Kind::number, IMUNAV_REF(double, gnss.velocity_noise_scale), kPositive, {},
       false, "", "multiplies the reported s_acc"},
      {"gnss.default_h_acc_m", Kind::number, IMUNAV_REF(double, gnss.default_h_acc_m), kPositive, {}, false, "m",
       "horizontal 1-sigma used when a row has no h_acc"},
      {"gnss.default_v_acc_m", Kind::number, IMUNAV_REF(double, gnss.default_v_acc_m), kPositive, {}, false, "m",
       "vertical 1-sigma used when a row has no v_acc"},
      {"gnss.default_s_acc_m_s", Kind::number, IMUNAV_REF(double, gnss.default_s_acc_m_s), kPositive, {}, false,
       "m/s", "speed 1-sigma used when a row has no s_acc"},
      {"gnss.gate_probability", Kind::number, IMUNAV_REF(double, gnss.gate_probability), kProbability, {}, false,
       "", "chi-square gate on the GNSS innovation: probability of accepting a consistent fix (1 disables)"},
      {"gnss.reset_after_gated", Kind::integer, IMUNAV_REF(int, gnss.reset_after_gated), kNonNegative, {}, false,
       "", "after this many consecutive gated fixes the position restarts from the fix (divergence reset, "
       "counted); 0 never resets"},
      {"gnss.time_offset_s", Kind::number, IMUNAV_REF(double, gnss.time_offset_s), kTimeOffset, {}, false, "s",
       "receiver latency: a gnss.csv row stamped t is the antenna state at t - time_offset_s (positive when fixes "
       "are stamped late); each update is applied at that time between IMU samples; tunable; 0: unknown, estimated "
       "when gnss.estimate_time_offset is on"},
      {"gnss.velocity_lag_s", Kind::number, IMUNAV_REF(double, gnss.velocity_lag_s), kTimeOffset, {}, false, "s",
       "how much later than its position a row's velocity is (a receiver that smooths its velocity): the velocity "
       "stamped t describes t - time_offset_s - velocity_lag_s; applied by interpolating between consecutive fixes' "
       "velocities (a fix without a neighbour within 3 fix intervals loses its velocity, counted); estimated with "
       "the latency when gnss.estimate_time_offset is on and both are 0"},
      {"gnss.estimate_time_offset", Kind::boolean, IMUNAV_REF(bool, gnss.estimate_time_offset), kAny, {}, false, "",
       "when gnss.time_offset_s is 0, estimate the receiver latency (maximum likelihood of the GNSS innovations over "
       "forward passes of the first gnss.time_offset_window_s) and apply it when a likelihood-ratio test finds it "
       "(summary gnss_time_offset_estimate)"},
      {"gnss.time_offset_max_s", Kind::number, IMUNAV_REF(double, gnss.time_offset_max_s), kPositive, {}, false, "s",
       "largest latency the estimation searches (it searches [-max/4, max]; a negative or boundary best is not "
       "applied)"},
      {"gnss.time_offset_window_s", Kind::number, IMUNAV_REF(double, gnss.time_offset_window_s), kPositive, {}, false,
       "s", "the estimation's passes run over this long from the first GNSS fix (its run-time cost)"},
      {"gnss.time_offset_p_value", Kind::number, IMUNAV_REF(double, gnss.time_offset_p_value), kProbability, {}, false,
       "", "significance of the likelihood-ratio test (chi-square, 1 dof) an estimated latency must pass to be "
       "applied: the chance of applying one to a receiver without latency"},
      {"gnss.estimate_correlation", Kind::boolean, IMUNAV_REF(bool, gnss.estimate_correlation), kAny, {}, false, "",
       "estimate whether the GNSS position errors are correlated over many fixes (the fix-to-fix changes against the "
       "filter's velocity, over the first ten minutes, compared with the reported accuracies) and, when they "
       "significantly are, raise the position noise so that one correlation time of fixes counts as about one "
       "independent fix (summary gnss_correlation_estimate); only when gnss.correlation_noise_scale is 1"},
      {"gnss.correlation_noise_scale", Kind::number, IMUNAV_REF(double, gnss.correlation_noise_scale), kPositive, {},
       false, "", "factor on the GNSS position noise for errors correlated over many fixes (1: independent fixes), "
       "on top of gnss.position_noise_scale; what gnss.estimate_correlation sets when it applies, and given, "
       "not estimated"},

      {"mag.enabled", Kind::boolean, IMUNAV_REF(bool, mag.enabled), kAny, {}, false, "", "fuse mag.csv"},
      {"mag.noise_ut", Kind::number, IMUNAV_REF(double, mag.noise_ut), kPositive, {}, false, "uT",
       "magnetometer measurement 1-sigma per axis"},
      {"mag.gate_probability", Kind::number, IMUNAV_REF(double, mag.gate_probability), kProbability, {}, false, "",
       "chi-square gate on the magnetometer innovation (1 disables)"},
      {"mag.judge", Kind::boolean, IMUNAV_REF(bool, mag.judge), kAny, {}, false, "",
       "judge the magnetometer before trusting it (summary mag_judge): field magnitude and inclination against the "
       "World Magnetic Model, heading against a GNSS-aided pass without it; used, de-weighted or disabled by the "
       "tolerances and limits below; false: used as given"},
      {"mag.judge_window_s", Kind::number, IMUNAV_REF(double, mag.judge_window_s), kPositive, {}, false, "s",
       "the judge's window: each check takes the median per window, then the median over the windows"},
      {"mag.magnitude_tolerance_pct", Kind::number, IMUNAV_REF(double, mag.magnitude_tolerance_pct), kPositive, {},
       false, "%", "field magnitude (bias removed) off the model, or varying over the windows, by more than this: "
       "de-weighted"},
      {"mag.magnitude_limit_pct", Kind::number, IMUNAV_REF(double, mag.magnitude_limit_pct), kPositive, {}, false,
       "%", "field magnitude off or varying by more than this: disabled"},
      {"mag.inclination_tolerance_deg", Kind::number, IMUNAV_REF(double, mag.inclination_tolerance_deg), kPositive,
       {}, false, "deg", "field inclination off the model by more than this: de-weighted"},
      {"mag.inclination_limit_deg", Kind::number, IMUNAV_REF(double, mag.inclination_limit_deg), kPositive, {}, false,
       "deg", "field inclination off the model by more than this: disabled"},
      {"mag.heading_tolerance_deg", Kind::number, IMUNAV_REF(double, mag.heading_tolerance_deg), kPositive, {},
       false, "deg", "magnetic heading off the GNSS-aided heading by more than this (upper quartile over the windows "
       "where the pass without the magnetometer knows its yaw to 2 deg): de-weighted"},
      {"mag.heading_limit_deg", Kind::number, IMUNAV_REF(double, mag.heading_limit_deg), kPositive, {}, false, "deg",
       "magnetic heading off the GNSS-aided heading by more than this: disabled"},
      {"mag.heading_min_speed_m_s", Kind::number, IMUNAV_REF(double, mag.heading_min_speed_m_s), kNonNegative, {},
       false, "m/s", "the heading is compared only while the estimated speed is above this"},
      {"mag.bias_ut", Kind::vector3, IMUNAV_REF(V, mag.bias_ut), kAny, {}, false, "uT",
       "a known hard-iron bias of the magnetometer in body axes (a calibration's offset): the bias state starts "
       "here when every mag.bias_sigma_ut is > 0, instead of at 0 or at the judge's fit"},
      {"mag.bias_sigma_ut", Kind::vector3, IMUNAV_REF(V, mag.bias_sigma_ut), kNonNegative, {}, false, "uT",
       "the 1-sigma of mag.bias_ut; 0 (the default): no bias is known (init.sigma_mag_bias_ut, or the judge's fit)"},

      {"init.still_window_s", Kind::number, IMUNAV_REF(double, init.still_window_s), kNonNegative, {}, false, "s",
       "length of the leveling window at the start"},
      {"init.heading_source", Kind::string, IMUNAV_REF(std::string, init.heading_source), kAny,
       {"auto", "mag", "course", "fixed"}, false, "",
       "how the initial heading is found: mag (tilt-compensated magnetometer + WMM declination), course "
       "(GNSS in-motion alignment), fixed (heading_deg); auto: course if there is GNSS (the magnetometer "
       "when the motion never aligns it), else mag if there is a magnetometer, else fixed"},
      {"init.heading_deg", Kind::number, IMUNAV_REF(double, init.heading_deg), kAngle, {}, false, "deg",
       "initial heading (yaw) when heading_source is fixed"},
      {"init.course_min_speed_m_s", Kind::number, IMUNAV_REF(double, init.course_min_speed_m_s), kNonNegative, {},
       false, "m/s", "GNSS speed above which fixes feed the in-motion heading alignment instead of being fused"},
      {"init.alignment_min_dv_m_s", Kind::number, IMUNAV_REF(double, init.alignment_min_dv_m_s), kPositive, {},
       false, "m/s", "root-sum-square GNSS velocity change the in-motion heading alignment waits for"},
      {"init.alignment_max_sigma_yaw_deg", Kind::number, IMUNAV_REF(double, init.alignment_max_sigma_yaw_deg), kPositive,
       {}, false, "deg", "the in-motion heading alignment waits until the 1-sigma of its yaw fit is below this"},
      {"init.sigma_roll_pitch_deg", Kind::number, IMUNAV_REF(double, init.sigma_roll_pitch_deg), kPositive, {},
       false, "deg", "initial 1-sigma of roll and pitch"},
      {"init.sigma_yaw_deg", Kind::number, IMUNAV_REF(double, init.sigma_yaw_deg), kPositive, {}, false, "deg",
       "initial 1-sigma of yaw after magnetometer or fixed alignment; upper bound for the GNSS alignment"},
      {"init.sigma_velocity_m_s", Kind::number, IMUNAV_REF(double, init.sigma_velocity_m_s), kPositive, {}, false,
       "m/s", "initial 1-sigma of each velocity component"},
      {"init.sigma_gyro_bias_deg_s", Kind::number, IMUNAV_REF(double, init.sigma_gyro_bias_deg_s), kPositive, {},
       false, "deg/s", "initial 1-sigma of each gyro bias"},
      {"init.sigma_accel_bias_m_s2", Kind::number, IMUNAV_REF(double, init.sigma_accel_bias_m_s2), kPositive, {},
       false, "m/s^2", "initial 1-sigma of each accelerometer bias"},
      {"init.sigma_mag_field_ut", Kind::number, IMUNAV_REF(double, init.sigma_mag_field_ut), kPositive, {}, false,
       "uT", "initial 1-sigma of each geomagnetic field component about the World Magnetic Model's (known to a few "
       "hundred nT)"},
      {"init.sigma_mag_bias_ut", Kind::number, IMUNAV_REF(double, init.sigma_mag_bias_ut), kPositive, {}, false,
       "uT", "initial 1-sigma of each magnetometer bias where the judge could not fit the bias (no GNSS-aided attitude, "
       "mag.judge false); else the fit and its 1-sigma (summary mag_judge)"},

      {"reference.set", Kind::boolean, IMUNAV_REF(bool, reference.set), kAny, {}, false, "",
       "use lat_deg, lon_deg, alt_m as the NED reference point; implied true when all three are given; false: "
       "the first fused GNSS fix is the reference"},
      {"reference.lat_deg", Kind::number, IMUNAV_REF(double, reference.lat_deg), kLatitude, {}, false, "deg",
       "reference latitude (WGS84)"},
      {"reference.lon_deg", Kind::number, IMUNAV_REF(double, reference.lon_deg), kLongitude, {}, false, "deg",
       "reference longitude (WGS84)"},
      {"reference.alt_m", Kind::number, IMUNAV_REF(double, reference.alt_m), kAny, {}, false, "m",
       "reference height above the WGS84 ellipsoid"},

      {"smoother.enabled", Kind::boolean, IMUNAV_REF(bool, smoother.enabled), kAny, {}, false, "",
       "Rauch-Tung-Striebel smoothing: every epoch uses the whole recording (imunav fuse --smooth)"},
      {"smoother.checkpoint_samples", Kind::integer, IMUNAV_REF(int, smoother.checkpoint_samples), kPositive, {},
       false, "", "IMU samples per segment the smoother replays from a checkpoint (memory against time)"},

      {"zupt.enabled", Kind::boolean, IMUNAV_REF(bool, zupt.enabled), kAny, {}, false, "",
       "zero-velocity (ZUPT) and zero-angular-rate (ZARU) updates while the still detector says the device is "
       "still (imunav fuse --zupt; on whenever vehicle or walking mode is)"},
      {"zupt.window_s", Kind::number, IMUNAV_REF(double, zupt.window_s), kPositive, {}, false, "s",
       "trailing window of IMU samples the still detector looks at"},
      {"zupt.accel_std_m_s2", Kind::number, IMUNAV_REF(double, zupt.accel_std_m_s2), kPositive, {}, false, "m/s^2",
       "still: standard deviation of the specific-force magnitude over the window below this"},
      {"zupt.accel_gravity_tol_m_s2", Kind::number, IMUNAV_REF(double, zupt.accel_gravity_tol_m_s2), kPositive, {},
       false, "m/s^2", "still: mean specific-force magnitude within this of gravity, and the mean specific-force vector within "
       "this of the gravity the estimated attitude predicts (a smooth acceleration is not still)"},
      {"zupt.gyro_rad_s", Kind::number, IMUNAV_REF(double, zupt.gyro_rad_s), kPositive, {}, false, "rad/s",
       "still: mean angular-rate magnitude over the window below this, the gyro's zero-rate offset (the "
       "leveling window's mean rate) taken out"},
      {"zupt.max_speed_m_s", Kind::number, IMUNAV_REF(double, zupt.max_speed_m_s), kPositive, {}, false, "m/s",
       "no ZUPT while the estimated speed is above this (motion at constant velocity looks still to any IMU-only "
       "detector)"},
      {"zupt.velocity_noise_m_s", Kind::number, IMUNAV_REF(double, zupt.velocity_noise_m_s), kPositive, {}, false,
       "m/s", "ZUPT measurement 1-sigma per axis"},
      {"zupt.zaru", Kind::boolean, IMUNAV_REF(bool, zupt.zaru), kAny, {}, false, "",
       "with each accepted ZUPT also the ZARU: the window-mean measured rate is the gyro bias"},
      {"zupt.rate_noise_rad_s", Kind::number, IMUNAV_REF(double, zupt.rate_noise_rad_s), kPositive, {}, false,
       "rad/s", "ZARU measurement 1-sigma per axis (of the window-mean rate)"},
      {"zupt.update_rate_hz", Kind::number, IMUNAV_REF(double, zupt.update_rate_hz), kPositive, {}, false, "Hz",
       "ZUPT / ZARU updates per second while still"},
      {"zupt.gate_probability", Kind::number, IMUNAV_REF(double, zupt.gate_probability), kProbability, {}, false, "",
       "chi-square gate on the ZUPT and ZARU innovations (1 disables: after a free-inertial stretch the velocity error is "
       "far outside any gate, and a still device has no velocity); a ZARU follows only an accepted ZUPT"},
      {"zupt.aided_gate_probability", Kind::number, IMUNAV_REF(double, zupt.aided_gate_probability), kProbability, {}, false,
       "", "chi-square gate on the ZUPT (and the still window's rate check) while GNSS aids, a position fused within "
       "zupt.aided_window_s: the velocity is known then, and an innovation beyond the gate is motion the detector cannot "
       "see (a car pulling away smoothly); the stricter of this and zupt.gate_probability applies"},
      {"zupt.aided_window_s", Kind::number, IMUNAV_REF(double, zupt.aided_window_s), kPositive, {}, false, "s",
       "a ZUPT counts as GNSS-aided (zupt.aided_gate_probability) when a GNSS position was fused within this before it"},

      {"vehicle.enabled", Kind::boolean, IMUNAV_REF(bool, vehicle.enabled), kAny, {}, false, "",
       "land-vehicle mode (imunav fuse --vehicle): non-holonomic constraint while moving, ZUPT when stopped"},
      {"vehicle.mount_rpy_deg", Kind::vector3, IMUNAV_REF(V, vehicle.mount_rpy_deg), kAngle, {}, false, "deg",
       "roll, pitch, yaw of the IMU body frame in the vehicle frame (x forward, y right, z down)"},
      {"vehicle.lateral_noise_m_s", Kind::number, IMUNAV_REF(double, vehicle.lateral_noise_m_s), kPositive, {},
       false, "m/s", "1-sigma of the vehicle-frame lateral velocity (0)"},
      {"vehicle.vertical_noise_m_s", Kind::number, IMUNAV_REF(double, vehicle.vertical_noise_m_s), kPositive, {},
       false, "m/s", "1-sigma of the vehicle-frame vertical velocity (0)"},
      {"vehicle.min_speed_m_s", Kind::number, IMUNAV_REF(double, vehicle.min_speed_m_s), kNonNegative, {}, false,
       "m/s", "the constraint is applied while the estimated speed is above this"},
      {"vehicle.estimate_mount", Kind::boolean, IMUNAV_REF(bool, vehicle.estimate_mount), kAny, {}, false, "",
       "replace mount_rpy_deg by the pitch and yaw of the forward axis that the GNSS-aided reference pass finds (the "
       "mean direction of the body-frame velocity while driving; roll is not observable this way and stays); "
       "summary platform.mount"},
      {"vehicle.still_accel_change_m_s2", Kind::number, IMUNAV_REF(double, vehicle.still_accel_change_m_s2), kPositive,
       {}, false, "m/s^2", "still (vehicle mode, and without a platform aid while GNSS aids): also the mean specific-force vector (body axes) within this of its "
       "value once the still period has lasted zupt.window_s; the updates of a still period cannot hide a slow start "
       "this way, as they can tilt the attitude the gravity check uses"},
      {"vehicle.axle_offset_m", Kind::number, IMUNAV_REF(double, vehicle.axle_offset_m), kNonNegative, {}, false, "m",
       "1-sigma of the unknown distance from the IMU to the rear axle: in a turn at yaw rate w the IMU moves "
       "sideways at w times that distance, so the lateral 1-sigma is the root sum square of lateral_noise_m_s and "
       "the yaw rate times axle_offset_m"},
      {"vehicle.update_rate_hz", Kind::number, IMUNAV_REF(double, vehicle.update_rate_hz), kPositive, {}, false,
       "Hz", "non-holonomic updates per second while moving"},
      {"vehicle.gate_probability", Kind::number, IMUNAV_REF(double, vehicle.gate_probability), kProbability, {},
       false, "", "chi-square gate on the non-holonomic innovation (1 disables); the ZUPT of vehicle mode is gated at least as "
       "strictly (a smooth constant acceleration looks still to the detector), and a still window whose mean rate fails "
       "the same gate against the gyro bias state is not still (a car creeping at a steady pace)"},

      {"walking.enabled", Kind::boolean, IMUNAV_REF(bool, walking.enabled), kAny, {}, false, "",
       "handheld walking mode (imunav fuse --walking): step detection and a per-step velocity update, ZUPT "
       "when still"},
      {"walking.peak_threshold_m_s2", Kind::number, IMUNAV_REF(double, walking.peak_threshold_m_s2), kPositive, {},
       false, "m/s^2", "a step starts when the smoothed specific-force magnitude rises this far above its 1 s trailing mean and ends when it falls back below it"},
      {"walking.smoothing_s", Kind::number, IMUNAV_REF(double, walking.smoothing_s), kNonNegative, {}, false, "s",
       "moving-average window of the specific-force magnitude before the peak search"},
      {"walking.min_step_interval_s", Kind::number, IMUNAV_REF(double, walking.min_step_interval_s), kPositive, {},
       false, "s", "peaks closer than this are one step"},
      {"walking.max_step_interval_s", Kind::number, IMUNAV_REF(double, walking.max_step_interval_s), kPositive, {},
       false, "s", "a longer interval between steps is a pause: the first step after it gets the running step period"},
      {"walking.step_length_model", Kind::string, IMUNAV_REF(std::string, walking.step_length_model), kAny,
       {"weinberg", "fixed"}, false, "",
       "step length: weinberg K (amax - amin)^(1/4) over the step, or the fixed step_length_m"},
      {"walking.weinberg_k", Kind::number, IMUNAV_REF(double, walking.weinberg_k), kPositive, {}, false, "",
       "K of the Weinberg step length (accelerations in m/s^2, length in m)"},
      {"walking.step_length_m", Kind::number, IMUNAV_REF(double, walking.step_length_m), kPositive, {}, false, "m",
       "step length when step_length_model is fixed"},
      {"walking.speed_noise_m_s", Kind::number, IMUNAV_REF(double, walking.speed_noise_m_s), kPositive, {}, false,
       "m/s", "1-sigma of the per-step forward speed (step length / step period)"},
      {"walking.lateral_noise_m_s", Kind::number, IMUNAV_REF(double, walking.lateral_noise_m_s), kPositive, {},
       false, "m/s", "1-sigma of the per-step lateral speed (0, across the device's forward axis)"},
      {"walking.vertical_noise_m_s", Kind::number, IMUNAV_REF(double, walking.vertical_noise_m_s), kPositive, {},
       false, "m/s", "1-sigma of the per-step vertical speed (0); loose because at the step instant the device bobs "
       "(several tenths of a m/s at a fixed phase of the gait), which a tight value turns into a height drift"},
      {"walking.gate_probability", Kind::number, IMUNAV_REF(double, walking.gate_probability), kProbability, {},
       false, "", "chi-square gate on the step innovation (1 disables)"},

      {"platform.detect", Kind::boolean, IMUNAV_REF(bool, platform.detect), kAny, {}, false, "",
       "unless vehicle.enabled or walking.enabled is set, tell a land vehicle, a walker or neither from the "
       "recording and switch the matching aid on (imunav fuse --platform; summary platform)"},
      {"platform.min_moving_s", Kind::number, IMUNAV_REF(double, platform.min_moving_s), kPositive, {}, false, "s",
       "moving time (vehicle: above vehicle_min_speed_m_s with the heading known; walking: not still) a decision needs"},
      {"platform.vehicle_min_speed_m_s", Kind::number, IMUNAV_REF(double, platform.vehicle_min_speed_m_s), kPositive,
       {}, false, "m/s", "the vehicle test looks at the reference pass where it is faster than this"},
      {"platform.vehicle_max_lateral_ratio", Kind::number, IMUNAV_REF(double, platform.vehicle_max_lateral_ratio),
       kPositive, {}, false, "", "a vehicle: the median share of the speed across the mean forward axis (the sine of the angle between them) below this"},
      {"platform.vehicle_max_roll_deg", Kind::number, IMUNAV_REF(double, platform.vehicle_max_roll_deg), kPositive,
       {}, false, "deg", "a vehicle: the 90th percentile of the roll about the forward axis, from its median, below this"},
      {"platform.vehicle_min_still_fraction", Kind::number, IMUNAV_REF(double, platform.vehicle_min_still_fraction),
       kProbability, {}, false, "", "a vehicle: of the time it is slower than 0.3 m/s (when 10 s or more) at least this "
       "share still to the still detector (zupt.*); a multicopter hovers instead"},
      {"platform.walking_min_fraction", Kind::number, IMUNAV_REF(double, platform.walking_min_fraction), kProbability,
       {}, false, "", "a walker: at least this share of the moving windows has a step cadence"},
      {"platform.walking_max_speed_m_s", Kind::number, IMUNAV_REF(double, platform.walking_max_speed_m_s), kPositive,
       {}, false, "m/s", "a walker: the median speed of the reference pass while stepping is below this"},
      {"platform.walking_max_axis_offset_deg", Kind::number, IMUNAV_REF(double, platform.walking_max_axis_offset_deg),
       kPositive, {}, false, "deg", "the walking aid takes the device's x axis as the walking direction: switched on "
       "only if the median angle between them is below this"},

      {"platform.walking_aid", Kind::boolean, IMUNAV_REF(bool, platform.walking_aid), kAny, {}, false, "",
       "switch the walking aid on for a detected walker (its ZUPT, and its step update in GNSS outages)"},
      {"platform.walking_gnss_gap_s", Kind::number, IMUNAV_REF(double, platform.walking_gnss_gap_s), kNonNegative, {},
       false, "s", "a detected walker's step update runs only this long after the last fused GNSS position (0: "
       "always): its step length model is not calibrated to the walker, and over a shorter outage the IMU alone "
       "(a MEMS IMU drifts metres in 10-20 s) does better than it; walking.enabled keeps the steps always on"},

      {"output.rate_hz", Kind::number, IMUNAV_REF(double, output.rate_hz), kNonNegative, {}, false, "Hz",
       "rate of trajectory.csv rows; 0: one row per IMU sample"},
      {"output.extra_columns", Kind::boolean, IMUNAV_REF(bool, output.extra_columns), kAny, {}, false, "",
       "append bgx..bgz, bax..baz, mn,me,md, bmx..bmz after the contract columns"},
  };
  return t;
}

#undef IMUNAV_REF

const char* const kSections[] = {"process_noise", "imu", "gnss", "mag", "init", "reference", "output", "smoother",
                                 "zupt", "vehicle", "walking", "platform"};

bool is_section(const std::string& k) {
  return std::find(std::begin(kSections), std::end(kSections), k) != std::end(kSections);
}

const Entry* find_entry(const std::string& key) {
  for (const auto& e : table())
    if (key == e.key) return &e;
  return nullptr;
}

std::string type_text(const Entry& e) {
  switch (e.kind) {
    case Kind::boolean: return "boolean";
    case Kind::string: {
      if (e.choices.empty()) return e.iso8601 ? "string (ISO 8601 or empty)" : "string";
      std::string s;
      for (const auto& c : e.choices) s += (s.empty() ? "\"" : " | \"") + c + "\"";
      return s;
    }
    case Kind::integer: {
      const std::string r = range_text(e.range, true);
      return r.empty() ? "integer" : "integer " + r;
    }
    case Kind::number: {
      const std::string r = range_text(e.range, false);
      return r.empty() ? "number" : "number " + r;
    }
    case Kind::vector3: {
      const std::string r = range_text(e.range, false);
      return "number or [x, y, z]" + (r.empty() ? std::string() : ", each " + r);
    }
  }
  return "";
}

json get_value(const Entry& e, const Config& cfg) {
  Config c = cfg;
  return std::visit(
      [&](auto f) -> json {
        const auto& v = f(c);
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
          if (v[0] == v[1] && v[1] == v[2]) return v[0];
          return json::array({v[0], v[1], v[2]});
        } else {
          return v;
        }
      },
      e.ref);
}

[[noreturn]] void unknown_key(const std::string& src, const std::string& key) {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const auto& e : table()) k.emplace_back(e.key);
    return k;
  }();
  std::string best = strict_json::closest_key(key, keys, std::max<std::size_t>(3, key.size() / 4));
  // A key given at the top level that exists inside a section, or vice versa.
  if (best.empty()) {
    for (const auto& e : table()) {
      const std::string k = e.key;
      const auto dot = k.find('.');
      const std::string leaf = dot == std::string::npos ? k : k.substr(dot + 1);
      const auto kdot = key.find('.');
      const std::string kleaf = kdot == std::string::npos ? key : key.substr(kdot + 1);
      if (leaf == kleaf) {
        best = k;
        break;
      }
    }
  }
  throw InputError(src, 0, key,
                   "unknown key '" + key + "'" + (best.empty() ? std::string() : " (did you mean '" + best + "'?)"),
                   FieldKind::none);
}

[[noreturn]] void type_error(const std::string& src, const std::string& key, const std::string& expected,
                             const json& v) {
  throw InputError(src, 0, key, "expected " + expected + ", got " + strict_json::describe(v), FieldKind::key);
}

double number_in(const Entry& e, const json& v, const std::string& src, const std::string& key) {
  if (!v.is_number()) type_error(src, key, "a number", v);
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(src, 0, key, "not a finite number", FieldKind::key);
  if (!e.range.contains(d))
    throw InputError(src, 0, key, "must be " + range_text(e.range, e.kind == Kind::integer) + ", got " + format_number(d),
                     FieldKind::key);
  return d;
}

void set_value(const Entry& e, Config& c, const json& v, const std::string& src) {
  const std::string key = e.key;
  switch (e.kind) {
    case Kind::number:
      std::get<double& (*)(Config&)>(e.ref)(c) = number_in(e, v, src, key);
      break;
    case Kind::integer: {
      if (!v.is_number()) type_error(src, key, "an integer", v);
      const double d = v.get<double>();
      if (!v.is_number_integer() && d != std::floor(d)) type_error(src, key, "an integer", v);
      std::get<int& (*)(Config&)>(e.ref)(c) = static_cast<int>(number_in(e, v, src, key));
      break;
    }
    case Kind::boolean:
      if (!v.is_boolean()) type_error(src, key, "a boolean (true or false)", v);
      std::get<bool& (*)(Config&)>(e.ref)(c) = v.get<bool>();
      break;
    case Kind::string: {
      if (!v.is_string()) type_error(src, key, e.choices.empty() ? std::string("a string") : "one of " + type_text(e), v);
      const std::string s = v.get<std::string>();
      if (!e.choices.empty() && std::find(e.choices.begin(), e.choices.end(), s) == e.choices.end())
        throw InputError(src, 0, key, "must be one of " + type_text(e) + ", got \"" + s + "\"", FieldKind::key);
      if (e.iso8601 && !s.empty() && !is_iso8601(s))
        throw InputError(src, 0, key, "not an ISO 8601 date/time: \"" + s + "\" (e.g. \"2025-08-28T17:30:22Z\")",
                         FieldKind::key);
      std::get<std::string& (*)(Config&)>(e.ref)(c) = s;
      break;
    }
    case Kind::vector3: {
      Eigen::Vector3d out;
      if (v.is_number()) {
        out.setConstant(number_in(e, v, src, key));
      } else if (v.is_array() && v.size() == 3) {
        for (std::size_t i = 0; i < 3; ++i)
          out[static_cast<Eigen::Index>(i)] = number_in(e, v[i], src, key + "[" + std::to_string(i) + "]");
      } else {
        type_error(src, key, "a number or an array of 3 numbers", v);
      }
      std::get<Eigen::Vector3d& (*)(Config&)>(e.ref)(c) = out;
      break;
    }
  }
}

}  // namespace

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> k;
    const Config d;
    for (const auto& e : table()) k.push_back({e.key, type_text(e), e.unit, e.description, get_value(e, d)});
    return k;
  }();
  return keys;
}

std::string config_reference_markdown() {
  std::string s = "| key | type | default | unit | meaning |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& k : config_keys()) {
    std::string type = k.type;
    // '|' would end the table cell.
    for (std::size_t p = 0; (p = type.find('|', p)) != std::string::npos; p += 2) type.replace(p, 1, "\\|");
    s += "| `" + k.key + "` | " + type + " | `" + k.default_value.dump() + "` | " + (k.unit.empty() ? "-" : k.unit) +
         " | " + k.description + " |\n";
  }
  return s;
}

Config default_config() { return Config{}; }

Config config_from_json(const nlohmann::json& j, const std::string& source_name) {
  const std::string& src = source_name;
  if (!j.is_object())
    throw InputError(src, 0, "", "expected a JSON object at the top level, got " + strict_json::describe(j),
                     FieldKind::none);
  Config c = default_config();
  bool ref_given = false, ref_set_given = false;
  int ref_coords = 0;
  std::string ref_missing;
  for (const auto& [k, v] : j.items()) {
    // "tuning_report" (written by imunav tune): informational, accepted and ignored if an object.
    if (k == "tuning_report") {
      if (!v.is_object()) type_error(src, k, "an object", v);
      continue;
    }
    if (is_section(k)) {
      if (!v.is_object()) type_error(src, k, "an object", v);
      for (const auto& [sk, sv] : v.items()) {
        const std::string full = k + "." + sk;
        const Entry* e = find_entry(full);
        if (!e) unknown_key(src, full);
        set_value(*e, c, sv, src);
      }
      if (k == "reference") {
        ref_given = true;
        ref_set_given = v.contains("set");
        for (const char* n : {"lat_deg", "lon_deg", "alt_m"}) {
          if (v.contains(n)) ++ref_coords;
          else ref_missing += (ref_missing.empty() ? "'" : ", '") + std::string(n) + "'";
        }
      }
    } else {
      const Entry* e = find_entry(k);
      if (!e) unknown_key(src, k);
      set_value(*e, c, v, src);
    }
  }
  if (ref_given) {
    if (ref_set_given) {
      if (c.reference.set && ref_coords != 3)
        throw InputError(src, 0, "reference", "\"set\": true needs lat_deg, lon_deg and alt_m (missing " +
                                                   ref_missing + ")",
                         FieldKind::key);
    } else if (ref_coords == 3) {
      c.reference.set = true;
    } else if (ref_coords > 0) {
      throw InputError(src, 0, "reference", "give all of lat_deg, lon_deg and alt_m (missing " + ref_missing + ")",
                       FieldKind::key);
    }
  }
  return c;
}

nlohmann::json config_to_json(const Config& config) {
  json j = json::object();
  for (const auto& e : table()) {
    std::string pointer = "/" + std::string(e.key);
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    j[json::json_pointer(pointer)] = get_value(e, config);
  }
  return j;
}

Config load_config(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(path, 0, "", "config file does not exist", FieldKind::none);
  return config_from_json(strict_json::parse_json_file(path), path);
}

}  // namespace imunav::io
