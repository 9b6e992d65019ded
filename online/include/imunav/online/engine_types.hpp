// The online engine's vocabulary (engine.hpp): its phases, what is pushed into it, its
// configuration (the host's defaults, configs/default.json, where the host has the key), its
// counts and its output. The C API's configuration maps onto Config in c_config.hpp.
#pragma once

#include <cstdint>
#include <limits>

#include "imunav/fusion/process_noise.hpp"
#include "imunav/fusion/update.hpp"
#include "imunav/online/step_detector.hpp"
#include "imunav/online/still_detector.hpp"

namespace imunav::online {

// A time difference on the engine's microsecond clock, in seconds.
template <typename T>
T seconds(std::int64_t dt_us) {
  return T(dt_us) * T(1e-6);
}

enum class Phase : std::uint8_t { Leveling = 0, Heading = 1, Navigating = 2 };
enum class HeadingSource : std::uint8_t { Auto = 0, Magnetometer = 1, Gnss = 2 };
// What became of a pushed sample.
enum class PushStatus : std::uint8_t {
  Queued = 0,   // accepted (fused later, at its time)
  Late = 1,     // older than the filter's time: not used (counted)
  Refused = 2,  // not finite, or an IMU time stamp that does not increase
  Dropped = 3,  // accepted, but the queue was full and its oldest entry was given up
};

template <typename T>
struct ImuIn {
  std::int64_t t_us = 0;
  fusion::Vec3<T> f_s = fusion::Vec3<T>::Zero();  // specific force, m/s^2, sensor axes
  fusion::Vec3<T> w_s = fusion::Vec3<T>::Zero();  // rate, rad/s, sensor axes
};
template <typename T>
struct MagIn {
  std::int64_t t_us = 0;
  fusion::Vec3<T> m_s = fusion::Vec3<T>::Zero();  // uT, sensor axes
};
template <typename T>
struct GnssIn {
  std::int64_t t_us = 0;                    // time of the fix (not of its arrival)
  std::int32_t lat_1e7 = 0, lon_1e7 = 0;    // WGS84, 1e-7 deg
  T height_m = T(0);                        // above the ellipsoid
  T h_acc_m = T(0), v_acc_m = T(0);         // 1-sigma; <= 0 or NaN: the configured defaults
  // NED velocity, m/s; NaN north/east: no velocity; NaN down only: a horizontal velocity.
  fusion::Vec3<T> v_n = fusion::Vec3<T>::Constant(std::numeric_limits<T>::quiet_NaN());
  T s_acc_m_s = T(0);                       // 1-sigma; <= 0 or NaN: the configured default
};

template <typename T>
struct Config {
  T imu_rate_hz = T(100);                  // nominal rate fs of the process noises
  fusion::ProcessNoise<T> noise = default_noise();
  fusion::Mat3<T> R_bs = fusion::Mat3<T>::Identity();      // IMU sensor axes -> FRD body
  fusion::Mat3<T> R_bs_mag = fusion::Mat3<T>::Identity();  // magnetometer sensor axes -> body
  fusion::Vec3<T> lever_arm_b = fusion::Vec3<T>::Zero();   // GNSS antenna in the body, m
  T horizon_s = T(0.25);                   // delayed fusion horizon (>= the latest arrival)
  // Gravity (down, m/s^2) until a fix sets the datum (then normal gravity there): without a
  // location standard gravity; the host gives its own (the reference's, 0 N 0 E without one).
  T gravity_m_s2 = T(9.80665);
  // Small corrections (magnetometer, aids) reach the output as a correction; a fix, a reset or
  // this long since the last one re-propagate it exactly over the horizon.
  T output_resync_s = T(0.5);
  // false: the output (output(), predicted to the newest sample) is not kept, for a host that
  // reads the delayed filter's rows (push_imu's on_step) and would pay its propagation per sample.
  bool keep_output = true;

  // Alignment (host keys init.*).
  T level_window_s = T(1);
  HeadingSource heading_source = HeadingSource::Auto;  // Auto: GNSS when a fix came while leveling
  fusion::Vec3<T> field_n_uT = fusion::Vec3<T>::Zero();  // the field at the site (NED); 0: unknown
  T sigma_roll_pitch_rad = T(2 * 0.0174532925199432958);
  T sigma_yaw_mag_rad = T(10 * 0.0174532925199432958);
  T sigma_velocity_m_s = T(0.5);
  T sigma_gyro_bias_rad_s = T(0.5 * 0.0174532925199432958);
  T sigma_accel_bias_m_s2 = T(0.2);
  T sigma_field_uT = T(0.5), sigma_field_unknown_uT = T(5), sigma_mag_bias_uT = T(20);
  // The scale-factor errors' initial 1-sigma and random walks (read by Engine<..., ScaleFactors>
  // only): 1 %, the order of a consumer MEMS IMU's specified tolerance.
  T sigma_gyro_scale = T(0.01), sigma_accel_scale = T(0.01);
  fusion::ScaleFactorNoise<T> scale_noise;
  T course_min_speed_m_s = T(0.2);
  T alignment_min_dv_m_s = T(1);
  T alignment_max_sigma_yaw_rad = T(5 * 0.0174532925199432958);

  // GNSS (host keys gnss.*).
  bool use_gnss_velocity = true;
  T default_h_acc_m = T(3), default_v_acc_m = T(5), default_s_acc_m_s = T(0.3);
  T position_noise_scale = T(1), velocity_noise_scale = T(1);
  // Innovation gates as NIS thresholds (the chi-square quantiles of the host's default
  // probabilities, so that firmware needs no quantile function): 0.9999 with 3 and 2 degrees
  // of freedom.
  T gnss_gate_nis3 = T(21.1075), gnss_gate_nis2 = T(18.4207);
  int reset_after_gated = 3;

  // Magnetometer.
  bool use_mag = true;
  T mag_noise_uT = T(2);
  T mag_gate_nis = T(16.2662);  // chi-square 0.999, 3 degrees of freedom
  // With the field at the site known (field_n_uT), the magnetometer is judged before it is
  // trusted (the host's magnitude and inclination limits, mag.*): the bias-corrected field's
  // magnitude against the model's and its inclination in the navigation frame against the
  // model's, each averaged over `mag_judge_tau_s`; beyond a limit, once the bias state has learnt
  // the hard iron, the magnetometer is suspended (not fused, counted) until both are back within
  // their tolerances.
  T mag_judge_tau_s = T(2);
  T mag_judge_bias_sigma_uT = T(2);
  T mag_magnitude_limit = T(0.25), mag_magnitude_tolerance = T(0.10);
  T mag_inclination_limit_rad = T(15 * 0.0174532925199432958), mag_inclination_tolerance_rad = T(5 * 0.0174532925199432958);

  // Still aid (ZUPT), vehicle aid (lateral and vertical velocity zero).
  bool zupt = true;
  T zupt_window_s = T(0.5), zupt_rate_hz = T(10), zupt_noise_m_s = T(0.02), zupt_max_speed_m_s = T(3);
  // Unlike the host's ZUPT (no gate), gated: a vehicle that pulls away smoothly can look still
  // (no vibration, |f| near g) while the filter already knows it moves.
  T zupt_gate_nis = T(21.1075);
  T zupt_aided_gate_nis = T(21.1075);  // while GNSS aids (zupt_aided_window_s); the host's is stricter than its free-inertial gate
  // While GNSS aids (a fix fused within zupt_aided_window_s; the host's zupt.aided_window_s),
  // also without the vehicle aid the still window's rate must be the gyro bias (not walking).
  T zupt_aided_window_s = T(2);
  // After each accepted ZUPT the zero-angular-rate update: the window's mean rate is the gyro bias.
  bool zaru = true;
  T zaru_noise_rad_s = T(0.005);
  StillThresholds<T> still;
  bool vehicle = false;
  fusion::Mat3<T> C_vb = fusion::Mat3<T>::Identity();  // body -> vehicle (forward, right, down)
  T vehicle_rate_hz = T(10), vehicle_lateral_noise_m_s = T(0.1), vehicle_vertical_noise_m_s = T(0.1);
  T vehicle_min_speed_m_s = T(1), vehicle_gate_nis = T(18.4207);
  // Walking aid (host keys walking.*): per detected step the forward speed L / period (lateral
  // and vertical 0) in the heading frame, only after `walking_gnss_gap_s` without a fused fix
  // (an uncalibrated step length is worse than the fixes or a short IMU bridge).
  bool walking = false;
  StepConfig<T> steps;
  T walking_speed_noise_m_s = T(0.15), walking_lateral_noise_m_s = T(0.15), walking_vertical_noise_m_s = T(1);
  T walking_gnss_gap_s = T(15), walking_gate_nis = T(21.1075);

  // The host defaults (configs/default.json process_noise.*).
  static fusion::ProcessNoise<T> default_noise() {
    fusion::ProcessNoise<T> n;
    n.gyroscope_noise.setConstant(T(1e-4));
    n.accelerometer_noise.setConstant(T(1));
    n.gyroscope_bias_noise.setConstant(T(1e-10));
    n.accelerometer_bias_noise.setConstant(T(1e-7));
    n.geomagnetic_vector_noise.setConstant(T(1e-9));
    n.magnetometer_bias_noise.setConstant(T(1e-6));
    return n;
  }
};

// A known pose at the first IMU sample for Engine::seed_pose (a warm start: stored at the last
// shutdown, given by another system): the body's position, attitude and velocity with their
// 1-sigmas, and the gyro bias when known. The other states start as after leveling.
template <typename T>
struct Pose {
  std::int64_t t_us = 0;                  // the first IMU sample's time
  std::int32_t lat_1e7 = 0, lon_1e7 = 0;  // the body's position
  T height_m = T(0);
  fusion::Quat<T> q_nb = fusion::Quat<T>::Identity();  // body -> NED
  fusion::Vec3<T> v_n = fusion::Vec3<T>::Zero();       // NED, m/s
  fusion::Vec3<T> gyro_bias_rad_s = fusion::Vec3<T>::Zero();
  fusion::Vec3<T> sigma_att_n_rad = fusion::Vec3<T>::Constant(T(0.0174532925199432958));  // about N, E, D
  T sigma_v_m_s = T(0.1), sigma_p_m = T(3);
};

struct SensorCounts {
  std::uint32_t received = 0;  // pushed
  std::uint32_t fused = 0;     // accepted by the filter
  std::uint32_t gated = 0;     // refused by the innovation gate
  std::uint32_t late = 0;      // older than the filter's time when pushed
  std::uint32_t dropped = 0;   // given up for a full queue (or before the filter could use it)
  std::uint32_t refused = 0;   // not finite / time not increasing
};
struct Counts {
  SensorCounts imu, mag, gnss_position, gnss_velocity;
  std::uint32_t imu_processed = 0;     // samples the delayed filter has propagated over
  std::uint32_t imu_gaps = 0;          // intervals longer than 1.5 nominal (1 / imu_rate_hz)
  std::uint32_t alignment_only = 0;    // fixes used only by the in-motion alignment
  std::uint32_t while_leveling = 0;    // fixes while leveling: they place the start, not fused
  std::uint32_t zupt = 0, vehicle = 0;  // aid updates fused
  std::uint32_t zupt_gated = 0, zaru = 0;
  std::uint32_t still_periods = 0;  // times the ZUPT check went from moving to at rest
  std::uint32_t mag_suspended = 0;  // magnetometer samples not fused: judged implausible
  std::uint32_t steps = 0, steps_fused = 0;  // detected while navigating; fused (in outages)
  std::uint32_t position_resets = 0, covariance_repairs = 0;
  // The motion leveling (motion_leveling.hpp) replaced the attitude: roll and pitch (leveled), and
  // with them the yaw (leveled_heading); 0 or 1 each.
  std::uint32_t motion_leveled = 0, motion_leveled_heading = 0;
};

// What the delayed filter did, told to an observer as it happens (Engine::set_observer): every
// update with its outcome and normalised innovation (NIS = r^T S^-1 r, chi-square with `dof`
// degrees of freedom when the filter is consistent), each position reset, covariance repair and
// gap in the IMU samples.
// The host turns them into innovations.csv and events.csv; firmware may log them.
enum class NoteStream : std::uint8_t { GnssPosition, GnssVelocity, Mag, Zupt, Zaru, Vehicle, Step, Filter, Imu };
enum class NoteKind : std::uint8_t {
  Update,            // status, nis, dof and log_det_S are the update's
  PositionReset,     // reset_after_gated fixes gated in a row: the position (and velocity) set to the fix
  CovarianceRepair,  // an accepted update left the covariance not positive: repaired
  ImuGap,            // IMU samples more than 1.5 nominal intervals apart: at the first, `value` the gap (s)
};
template <typename T>
struct Note {
  std::int64_t t_us = 0;  // the filter's time (the measurement's own)
  NoteKind kind = NoteKind::Update;
  NoteStream stream = NoteStream::Filter;
  fusion::UpdateStatus status = fusion::UpdateStatus::Accepted;
  std::uint8_t dof = 0;
  T nis = T(0);
  T log_det_S = T(0);  // ln det S (the likelihood's other term); NaN for a numerical failure
  T value = T(0);      // ImuGap: the gap, s
};
// Called synchronously inside push_*() / drain_one(); `context` is what set_observer was given.
template <typename T>
using Observer = void (*)(void* context, const Note<T>& note);

template <typename T>
struct Output {
  std::int64_t t_us = 0;           // time of the newest IMU sample
  Phase phase = Phase::Leveling;
  bool datum_valid = false;        // a fix has set the datum: lat/lon/height are meaningful
  fusion::Vec3<T> p_n = fusion::Vec3<T>::Zero();  // position of the body origin, m, from the datum
  fusion::Vec3<T> v_n = fusion::Vec3<T>::Zero();
  fusion::Quat<T> q_nb = fusion::Quat<T>::Identity();
  std::int32_t lat_1e7 = 0, lon_1e7 = 0;
  T height_m = T(0);
  // 1-sigma of the delayed filter: position, velocity (NED) and the attitude error about the
  // north, east and down axes (rad).
  fusion::Vec3<T> sigma_p_n = fusion::Vec3<T>::Zero(), sigma_v_n = fusion::Vec3<T>::Zero();
  fusion::Vec3<T> sigma_att_n = fusion::Vec3<T>::Zero();
};

}  // namespace imunav::online
