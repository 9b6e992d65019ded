// The filter's navigation frame: NED, or ENU (config "frame"), and the output row of a filter
// state (engine internal). Everything outside the filter (GNSS, the field model, the outputs)
// is NED; NavFrame maps vectors and attitudes in and out.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "imunav/base/trajectory_row.hpp"
#include "imunav/earth/earth.hpp"
#include "imunav/fusion/state.hpp"

namespace imunav::engine {

// C = R_enu_ned swaps x/y and flips z: a proper rotation (180 deg about (1,1,0)/sqrt 2).
struct NavFrame {
  Eigen::Matrix3d C = Eigen::Matrix3d::Identity();  // v_filter = C v_ned
  Eigen::Quaterniond q_C = Eigen::Quaterniond::Identity();

  static NavFrame make(const std::string& name) {
    NavFrame f;
    if (name == "ENU") {
      f.C << 0, 1, 0, 1, 0, 0, 0, 0, -1;
      f.q_C = Eigen::Quaterniond(f.C);
    }
    return f;
  }
  Eigen::Vector3d in(const Eigen::Vector3d& v_ned) const { return C * v_ned; }
  Eigen::Vector3d out(const Eigen::Vector3d& v_f) const { return C.transpose() * v_f; }
  Eigen::Matrix3d in(const Eigen::Matrix3d& P_ned) const { return C * P_ned * C.transpose(); }
  Eigen::Matrix3d out(const Eigen::Matrix3d& P_f) const { return C.transpose() * P_f * C; }
  Eigen::Quaterniond in(const Eigen::Quaterniond& q_ned_b) const { return q_C * q_ned_b; }
  Eigen::Quaterniond out(const Eigen::Quaterniond& q_f_b) const { return q_C.conjugate() * q_f_b; }
};

// The output row of state x, covariance P at time t: NED and geodetic position, attitude and
// their 1-sigmas, the biases per second (fs: the nominal IMU rate), the field in NED.
imunav::TrajectoryRow make_row(double t, const fusion::NominalVector<double>& x, const fusion::ErrorCovariance<double>& P,
                               double fs, const NavFrame& nav, const earth::LocalFrame& frame);

}  // namespace imunav::engine
