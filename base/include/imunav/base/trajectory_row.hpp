// One epoch of a fused trajectory: the columns of trajectory.csv (docs/dataset-format.md) as
// numbers. The engine produces it, io writes and reads it, analysis scores it.
#pragma once

#include <Eigen/Core>

#include <limits>

namespace imunav {

struct TrajectoryRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double t = kNaN;                                   // s
  double lat = kNaN, lon = kNaN, alt = kNaN;         // deg, deg, m above the WGS84 ellipsoid
  Eigen::Vector3d p_ned = Eigen::Vector3d::Constant(kNaN);  // n,e,d (m) about the reference point
  Eigen::Vector3d v_ned = Eigen::Vector3d::Constant(kNaN);  // vn,ve,vd (m/s)
  Eigen::Vector4d q_nb = Eigen::Vector4d::Constant(kNaN);   // qw,qx,qy,qz (Hamilton, body -> nav)
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Constant(kNaN);        // roll, pitch, yaw (deg)
  Eigen::Vector3d sigma_p = Eigen::Vector3d::Constant(kNaN);        // 1-sigma n,e,d (m)
  Eigen::Vector3d sigma_v = Eigen::Vector3d::Constant(kNaN);        // 1-sigma vn,ve,vd (m/s)
  Eigen::Vector3d sigma_rpy_deg = Eigen::Vector3d::Constant(kNaN);  // 1-sigma roll, pitch, yaw (deg)
  // Extra columns (written only with extra_columns; NaN when read from a file without them).
  Eigen::Vector3d b_g = Eigen::Vector3d::Constant(kNaN);  // gyro bias, rad/s
  Eigen::Vector3d b_a = Eigen::Vector3d::Constant(kNaN);  // accel bias, m/s^2
  Eigen::Vector3d m_n = Eigen::Vector3d::Constant(kNaN);  // geomagnetic field, NED, uT
  Eigen::Vector3d b_m = Eigen::Vector3d::Constant(kNaN);  // magnetometer bias, uT
};

}  // namespace imunav
