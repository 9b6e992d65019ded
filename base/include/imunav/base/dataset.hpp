// A dataset directory as defined by the contract (docs: ../shared/spec/dataset-format.md,
// copied to docs/dataset-format.md): imu.csv, mag.csv, gnss.csv, truth.csv, dataset.json.
// Samples are kept in the SENSOR axes exactly as read; `R_body_sensor` takes them to FRD body.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace imunav {

struct ImuSample {
  double t = 0;
  Eigen::Vector3d f_s = Eigen::Vector3d::Zero();  // specific force, m/s^2, sensor axes
  Eigen::Vector3d w_s = Eigen::Vector3d::Zero();  // angular rate, rad/s, sensor axes
};

struct MagSample {
  double t = 0;
  Eigen::Vector3d m_s = Eigen::Vector3d::Zero();  // magnetic field, uT, sensor axes
};

// Optional fields are NaN when the column is absent or the cell is empty.
struct GnssSample {
  double t = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;  // WGS84, height above the ellipsoid
  double h_acc_m = NAN, v_acc_m = NAN;         // 1-sigma
  Eigen::Vector3d v_ned = Eigen::Vector3d::Constant(NAN);  // m/s
  double s_acc_m_s = NAN;                      // 1-sigma speed accuracy
  int fix = -1;                                // -1: no value (column absent or empty cell); else 0..6
};

struct TruthSample {
  double t = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  Eigen::Vector3d v_ned = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector4d q_nb = Eigen::Vector4d::Constant(NAN);  // qw,qx,qy,qz (Hamilton, body->nav)
};

struct DatasetInfo {
  std::string name;
  std::string description;
  std::string start_utc;    // ISO 8601, empty when not given
  std::string time_origin;
  Eigen::Matrix3d R_body_sensor = Eigen::Matrix3d::Identity();  // v_body = R_body_sensor * v_sensor
  Eigen::Vector3d gnss_lever_arm_b = Eigen::Vector3d::Zero();   // metres, FRD body
  // Where truth.csv comes from (dataset.json "truth_source"), empty when not said; and whether it
  // is independent of the dataset's own sensors ("truth_independent", true when absent): false
  // for an autopilot's own estimate, which agrees with a fusion of the same sensors by construction.
  std::string truth_source;
  bool truth_independent = true;
};

struct Dataset {
  std::string dir;
  DatasetInfo info;
  std::vector<ImuSample> imu;
  std::vector<MagSample> mag;
  std::vector<GnssSample> gnss;
  std::vector<TruthSample> truth;
  // Things read_dataset() ignored or skipped, one sentence each naming the file (unknown
  // dataset.json keys, columns outside the contract, blank lines, ...). Empty for a clean dataset.
  std::vector<std::string> warnings;
};

}  // namespace imunav
