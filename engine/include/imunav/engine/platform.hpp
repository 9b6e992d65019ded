// Platform detection: what carries the IMU, so that the motion aid that fits it can be switched
// on without being asked (config platform). Two tests, each on what the recording shows:
//
//   vehicle   a land vehicle moves along one axis fixed in its body and barely rolls. On the
//             GNSS-aided reference pass (no magnetometer, no aid) where the speed is above
//             vehicle_min_speed_m_s and the heading is known: v_b = R_nb^T v_n; the forward axis
//             u is the principal axis of the unit vectors v_b / |v_b| (sign: along the larger
//             share of them, so reversing does not flip it); the lateral ratio
//             |v_b - (u . v_b) u| / |v_b| (median below vehicle_max_lateral_ratio plus what the
//             pass's own errors give a vehicle: 0.674 x the median of hypot(sigma_yaw,
//             sigma_v / |v|), the half-normal's median, at most the limit again; a multicopter
//             or a hand-held device moves sideways, a car does not); and the roll about u of
//             the body's down axis from its median (90th percentile below
//             vehicle_max_roll_deg: an aircraft or a bicycle banks into turns, a car leans a few
//             degrees). u is also the mounting: pitch and yaw of the vehicle's forward axis in
//             the IMU body frame (vehicle.estimate_mount), roll about it is not observable this
//             way and the constraint does not need it (its lateral and vertical noises are equal).
//   walking   a walker steps at 1.4-3 Hz. Over windows of kWalkWindow_s where the device is not
//             still, a window has a cadence when it holds steps (detect_steps) at a rate in that
//             band with regular intervals; walking when at least walking_min_fraction of the
//             moving windows do, their median reference speed (where known) is walking speed,
//             and the device's x axis (what the step update takes as forward) is within
//             walking_max_axis_offset_deg of the walking direction (median, where known).
//
// Neither, or too little motion to tell (min_moving_s): no aid ("none"). A detected walker's
// step update runs only in GNSS outages longer than platform.walking_gnss_gap_s (the engine's
// part): its step length model is not calibrated to the walker, and with fixes, or over an
// outage the IMU bridges by itself, a wrong length pulls the track away. The decision, its reason
// and the figures it rests on go to summary.json "platform".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "imunav/base/config.hpp"
#include "imunav/engine/motion_aids.hpp"

namespace imunav::engine {

constexpr double kWalkWindow_s = 4.0;
constexpr double kMinCadence_hz = 1.4, kMaxCadence_hz = 3.0;

// One sample of the reference pass (NED).
struct TrackSample {
  double t = 0;
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_n = Eigen::Vector3d::Zero();
  double sigma_yaw = NAN;  // rad
  bool heading_known = false;
  double sigma_v = NAN;    // horizontal velocity 1-sigma (RMS of north and east), m/s; NaN: not known
  double sigma_vd = NAN;   // vertical velocity 1-sigma, m/s; NaN: not known
};

struct PlatformDecision {
  std::string mode = "none";      // the aid applied: vehicle | walking | none
  std::string detected = "none";  // what the tests say: vehicle | walking | none
  std::string source = "detected";  // detected | configured (vehicle.enabled / walking.enabled) | off (platform.detect false)
  std::string reason;             // one sentence
  bool reference_pass = false;    // the vehicle test had the GNSS-aided pass
  double reference_end_t = NAN;   // where that pass stopped (ten minutes of motion, or the end)
  bool reference_smoothed = false;  // the track the tests read is the smoothed pass's (its first 5 minutes of motion)
  // Vehicle test.
  double vehicle_moving_s = 0;    // time above vehicle_min_speed_m_s with the heading known
  double lateral_ratio = NAN;     // median
  double lateral_allowance = NAN;  // what the reference pass's errors add to it: 0.674 x the median direction sigma, at most the limit
  double roll_p90_deg = NAN;
  double slow_s = 0;              // time below 0.3 m/s with the heading known
  double slow_still_fraction = NAN;  // share of it the still detector calls still
  double steep_s = 0;             // time climbing or descending steeply (a vertical take-off, a landing)
  Eigen::Vector3d forward_b = Eigen::Vector3d::Constant(NAN);  // u, unit, body axes
  // Walking test.
  double walk_moving_s = 0;       // time not still
  double cadence_fraction = NAN;  // share of the moving windows with a step cadence
  double cadence_hz = NAN;        // median step rate over those windows
  double walk_speed_m_s = NAN;    // median reference speed over those windows
  double walk_axis_offset_deg = NAN;  // median angle between the device x axis and the walking direction
  // Mounting (vehicle.estimate_mount): applied or not, and the angles of the IMU body in the
  // vehicle frame (vehicle.mount_rpy_deg convention).
  bool mount_estimated = false;
  Eigen::Vector3d mount_rpy_deg = Eigen::Vector3d::Zero();
};

// The two tests on a reference track (time-ordered, any rate; may be empty) and the steps the
// detector found in the whole recording (times t_imu of its samples). Fills every figure it can;
// mode is vehicle, walking or none.
PlatformDecision detect_platform(const std::vector<TrackSample>& track, const std::vector<Step>& steps,
                                 const std::vector<double>& t_imu, const std::vector<std::uint8_t>& still_imu,
                                 const imunav::PlatformConfig& c);

// Roll, pitch, yaw (deg) of the IMU body frame in the vehicle frame whose x axis is the body
// direction u: C_vb u = e_x with roll 0.
Eigen::Vector3d mount_from_forward_axis(const Eigen::Vector3d& u_b);

}  // namespace imunav::engine
