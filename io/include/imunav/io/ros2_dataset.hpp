// A ROS 2 bag (ros2_bag.hpp) as a contract dataset: which topics give the IMU, magnetometer and
// GNSS streams, their units and frames, and what was dropped.
//
//   IMU    a sensor_msgs/msg/Imu topic (the one with the most decoded messages, or the one named
//          in RosOptions::topics["imu"]): angular_velocity (rad/s), linear_acceleration (m/s^2,
//          specific force: REP-145 has gravity in it, +9.81 on z up at rest). A message whose
//          angular_velocity_covariance[0] or linear_acceleration_covariance[0] is -1 ("no
//          estimate", sensor_msgs/Imu) has no such data and is dropped.
//   mag    a sensor_msgs/msg/MagneticField topic (named, or of several the one whose median field
//          magnitude lies in the Earth's 22-67 uT with the steadiest magnitude), tesla x 1e6 = uT;
//          magnetic_field_covariance[0] = -1 drops the message.
//   GNSS   a sensor_msgs/msg/NavSatFix topic (named, or the one with the most fixes): status -1
//          (no fix) not used; lat, lon, alt (above the WGS84 ellipsoid; NaN altitude dropped);
//          fix = 3 for STATUS_FIX, 4 for SBAS / GBAS; h_acc = sqrt((c_EE + c_NN) / 2) and v_acc =
//          sqrt(c_UU) of position_covariance when position_covariance_type >= 1, else empty.
//   truth  a nav_msgs/msg/Odometry topic (named as "reference", or of several the one whose fit
//          is best) placed on the Earth by a fit to the GNSS fixes (ros2_reference.hpp:
//          a rotation about up and a shift; refused, with the reason, when the fit is poor or
//          ill-posed): pose -> lat, lon, alt; orientation (FLU child frame -> odometry frame)
//          -> q_nb (FRD -> NED); twist.linear (child frame) -> v_ned. Not independent (it is
//          fitted to the same fixes; robot_localization's output fuses them too):
//          DatasetInfo::truth_independent = false, truth_source says how it was placed.
// Frames: REP-103 body axes are FLU (x forward, y left, z up); imunav's are FRD, so the vectors
// are taken as (x, -y, -z). A frame_id ending in "_ned" (REP-145's name for a device that
// reports NED / FRD) is taken as FRD already. RosOptions::R_body_sensor then takes these FRD
// sensor axes to the body (dataset.json sensor_to_body).
// Time: t = header.stamp (sec + nanosec / 1e9): ROS time, UNIX seconds unless the bag was
// recorded with simulated time; a zero stamp falls back to the receive time (messages.timestamp)
// and is counted. Each stream is sorted by t; samples not later than the previous one or with
// non-finite values are dropped and counted.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/ros2_bag.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace imunav::io {

struct RosOptions {
  // The FRD sensor axes (after the FLU -> FRD flip) to the body; identity: the IMU is the body.
  Eigen::Matrix3d R_body_sensor = Eigen::Matrix3d::Identity();
  // Topic names chosen by the caller: "imu", "mag", "gnss", "reference" -> topic name; a named topic must
  // exist with the right type (InputError otherwise). Unnamed streams are chosen by type.
  std::map<std::string, std::string> topics;
};

// What the conversion took and dropped (nothing dropped without a count).
struct RosConversion {
  std::string imu_topic, mag_topic, gnss_topic;  // empty: none used
  std::vector<std::string> candidates;            // "imu /imu/data: 12000 messages (taken)", one per topic of a used type
  std::size_t imu_samples = 0, mag_samples = 0, gnss_fixes = 0;
  std::size_t imu_dropped = 0, mag_dropped = 0, gnss_dropped = 0;  // non-finite, not later, or no data (-1 covariance)
  std::size_t imu_no_data = 0, mag_no_data = 0;  // of those: covariance[0] = -1
  std::size_t receive_time_used = 0;             // zero header stamps: the receive time taken instead
  std::size_t out_of_order = 0;                  // samples whose stamp is earlier than the one before (sorted)
  std::size_t gnss_no_fix = 0;                   // status -1: not used
  std::size_t imu_gaps = 0;                      // IMU intervals longer than 3 x the median interval
  double largest_imu_gap_s = 0, largest_imu_gap_t = 0;
  double t_first = 0, t_last = 0;
  std::string imu_frame, mag_frame, gnss_frame;  // header.frame_id of the first message taken
  bool imu_ned = false;                          // frame_id ending in _ned: taken as FRD
  std::vector<std::string> unused_topics;        // "/camera/image (sensor_msgs/msg/Image, 300 messages)"
  // The Odometry reference (truth.csv), when one was placed.
  std::string reference_topic, reference_frame, reference_child_frame;
  std::size_t reference_samples = 0, reference_dropped = 0, reference_fixes = 0;
  double reference_psi_deg = 0, reference_rms_m = 0;  // the fit: rotation to east-north-up, horizontal residual
};

// The dataset of a bag; InputError (naming the bag) if it has no IMU topic with two usable samples
// or a topic named in the options is missing or of another type.
Dataset ros2_to_dataset(const RosBag& bag, const RosOptions& options = {}, RosConversion* conv = nullptr);

}  // namespace imunav::io
