// Errors of a trajectory against a reference (truth.csv), compared at the reference epochs
// with the trajectory interpolated linearly in time (quaternions by slerp).
#pragma once

#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "imunav/base/dataset.hpp"
#include "imunav/io/trajectory_writer.hpp"

namespace imunav::analysis {

struct ErrorStats {
  std::size_t epochs = 0;
  double horizontal_rms_m = 0, horizontal_max_m = 0, horizontal_p95_m = 0;
  double vertical_rms_m = 0;
  double velocity_rms_m_s = NAN;   // 3D, when the reference has velocity
  double attitude_rms_deg = NAN;   // rotation angle, when the reference has attitude
};

// The error (estimate - reference) at one reference epoch inside the trajectory's time span, in
// the local north-east-down frame about the first reference epoch.
struct EpochError {
  double t;
  double horizontal_m;
  double vertical_m;  // down
  Eigen::Vector3d dp_n = Eigen::Vector3d::Constant(NAN);  // north, east, down (m)
  double yaw_deg = NAN;  // ZYX Euler yaw, wrapped to -180 .. 180; NaN when either has no attitude
};

// `in_window`, when given, selects the reference epochs to score (e.g. those inside GNSS gaps).
// Epochs where the trajectory has no geodetic position (empty lat / lon / alt: a run without a
// geodetic reference) are not scored; with none left, epochs is 0.
// `point_b`: where on the platform the reference's positions are, in body axes (FRD, m) from the
// trajectory's point (the IMU). A receiver's own reference (RTK) is at its antenna, the dataset's
// `gnss_lever_arm_m`: the trajectory's position is compared as p_n + R_nb point_b (its attitude
// interpolated by slerp). Velocity and attitude are compared as they are.
ErrorStats evaluate(const std::vector<imunav::TrajectoryRow>& trajectory, const std::vector<imunav::TruthSample>& truth,
                    std::vector<EpochError>* per_epoch = nullptr,
                    const std::function<bool(double)>& in_window = nullptr,
                    const Eigen::Vector3d& point_b = Eigen::Vector3d::Zero());

nlohmann::json error_stats_to_json(const ErrorStats& e);

// Why a run without a geodetic reference (no GNSS fix, none configured; summary.json "reference":
// {"source": "none"}) cannot be scored: its verdict's reason, and the text where its accuracy is
// "not available".
inline constexpr const char* kNoGeodeticReference = "no GNSS fix: no geodetic reference; position is relative to the start";

}  // namespace imunav::analysis
