// What a run with the IMU scale-factor states (fusion ScaleFactors layout: imunav fuse and
// online --scale-factors, imu.scale_factor_states) reports of them: the relative scale errors
// (w_meas = (1 + k) w + b, likewise f, per body axis) and their 1-sigma at the end of the
// forward pass (the smoothed estimate there too); summary.json "scale_factors".
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "imunav/fusion/state.hpp"

namespace imunav::engine {

struct ScaleFactorEstimate {
  bool estimated = false;  // the run carried the states
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero(), gyro_sigma = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero(), accel_sigma = Eigen::Vector3d::Zero();
};

// From a filter of the ScaleFactors layout, in any scalar type.
template <class F>
ScaleFactorEstimate scale_factor_estimate(const F& f) {
  using G = fusion::State::GyroscopeScale;
  using A = fusion::State::AccelerometerScale;
  const auto& P = f.error_covariance();
  ScaleFactorEstimate e;
  e.estimated = true;
  e.gyro = f.gyro_scale().template cast<double>();
  e.accel = f.accel_scale().template cast<double>();
  e.gyro_sigma = fusion::cov<G, G>(P).diagonal().cwiseSqrt().template cast<double>();
  e.accel_sigma = fusion::cov<A, A>(P).diagonal().cwiseSqrt().template cast<double>();
  return e;
}

// summary.json's "scale_factors" (imunav fuse and imunav online write the same object).
nlohmann::json scale_factors_json(const ScaleFactorEstimate& e);

}  // namespace imunav::engine
