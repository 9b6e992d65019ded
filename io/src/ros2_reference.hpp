// A nav_msgs/msg/Odometry topic of a ROS 2 bag as a reference trajectory (truth.csv), placed on
// the Earth by a fit to the bag's GNSS fixes (used by ros2_dataset.cpp; docs/ros2.md).
//
// An Odometry pose is in a world-fixed local frame (REP-105: odom or map, z up) whose origin and
// heading are the robot's own: x along its first heading for wheel or visual odometry, east when
// robot_localization's navsat_transform made it. The frame is placed by the rigid motion that
// takes the odometry positions to the GNSS fixes at the same times in a local east-north-up
// frame at the first fix (GeographicLib::LocalCartesian):
//   e_i ~ Rz(psi) p_i + [t_e, t_n, t_u],
// psi and the horizontal shift by the 2-D Kabsch / Umeyama solution without scale
// (psi = atan2(sum(e_y p_x - e_x p_y), sum(e_x p_x + e_y p_y)) about the centroids), the vertical
// shift by the mean height difference. The placement is refused (with the reason) when fewer than
// 10 fixes fall within the odometry's span, when its track is too short to give psi to 1 deg,
// or when the fit leaves more than 3 x the fixes' horizontal accuracy (2.5 m when they give none).
// The result fits the GNSS by construction, so it is never an independent truth.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/ros2_bag.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace imunav::io::detail {

struct OdometryPlacement {
  bool placed = false;
  std::string why;  // when not placed: the reason, a sentence fragment
  std::string frame, child_frame;
  std::size_t samples = 0, dropped = 0;  // dropped: non-finite position, or not later than the one before
  std::size_t fixes = 0;                 // GNSS fixes paired with the odometry
  double psi_deg = 0;                    // the rotation about up from the odometry frame to east-north-up
  double rms_horizontal_m = 0, rms_vertical_m = 0;  // the fit's residuals at the fixes
  double limit_m = 0;                    // the largest horizontal RMS accepted
  double spread_m = 0;                   // RMS horizontal distance of the paired positions from their centroid
  bool attitude = false, velocity = false;
  std::vector<TruthSample> truth;        // NED velocity, FRD body attitude (FLU child frame flipped)
};

OdometryPlacement place_odometry(const RosTopic& topic, const std::vector<GnssSample>& gnss);

}  // namespace imunav::io::detail
